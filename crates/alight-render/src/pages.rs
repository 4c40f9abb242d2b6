//! Large per-frame buffers (the tables of rays, the radiance and class buffers) in memory of
//! their own, which Linux is asked to back with 2 MB pages (transparent huge pages, madvise
//! mode). A frame streams through about 13 MB of them: in 4 KB pages that is more pages than
//! the TLB holds, and its misses cost a few per cent of a frame on this machine; in 2 MB pages,
//! seven entries cover it. Elsewhere (or if the mapping fails) the buffer is an ordinary
//! allocation; the contents are the same either way.

use bytemuck::Pod;
use memmap2::MmapMut;

/// Size of a huge page, bytes.
const HUGE_PAGE: usize = 2 << 20;

/// A fixed-length, zero-initialised buffer of `T`.
pub struct PageBuf<T: Pod> {
    storage: Storage<T>,
    len: usize,
}

enum Storage<T> {
    /// An anonymous mapping, a whole number of huge pages, holding the values from `offset`
    /// (bytes; the first huge-page boundary in it).
    Mapped { map: MmapMut, offset: usize },
    /// An ordinary allocation.
    Heap(Vec<T>),
}

impl<T: Pod> PageBuf<T> {
    /// `len` zeros.
    pub fn zeroed(len: usize) -> Self {
        match Self::mapped(len) {
            Some(buf) => buf,
            None => PageBuf {
                storage: Storage::Heap(vec![T::zeroed(); len]),
                len,
            },
        }
    }

    /// The buffer in a mapping of its own with huge pages advised, if it is large enough to
    /// gain from them and the mapping works.
    fn mapped(len: usize) -> Option<Self> {
        let bytes = len.checked_mul(std::mem::size_of::<T>())?;
        if bytes < HUGE_PAGE / 2 || !cfg!(target_os = "linux") {
            return None;
        }
        // Rounded up to whole huge pages, plus one so that a boundary can be chosen.
        let pages = bytes.div_ceil(HUGE_PAGE) + 1;
        let map = MmapMut::map_anon(pages.checked_mul(HUGE_PAGE)?).ok()?;
        let start = map.as_ptr() as usize;
        let offset = start.next_multiple_of(HUGE_PAGE) - start;
        #[cfg(target_os = "linux")]
        {
            // Advice only: without it the pages are small, nothing else changes.
            let _ = map.advise_range(
                memmap2::Advice::HugePage,
                offset,
                bytes.div_ceil(HUGE_PAGE) * HUGE_PAGE,
            );
        }
        let buf = PageBuf {
            storage: Storage::Mapped { map, offset },
            len,
        };
        // The view must cast (page alignment covers any T); otherwise use the heap.
        (buf.try_slice().map(<[T]>::len) == Some(len)).then_some(buf)
    }

    /// The values, if the mapping's bytes cast to them.
    fn try_slice(&self) -> Option<&[T]> {
        match &self.storage {
            Storage::Mapped { map, offset } => {
                let bytes = map.get(*offset..*offset + self.len * std::mem::size_of::<T>())?;
                bytemuck::try_cast_slice(bytes).ok()
            }
            Storage::Heap(v) => Some(v),
        }
    }

    /// Whether the values live in a mapping of their own (else on the heap).
    #[cfg(test)]
    pub fn is_mapped(&self) -> bool {
        matches!(self.storage, Storage::Mapped { .. })
    }
}

impl<T: Pod> std::ops::Deref for PageBuf<T> {
    type Target = [T];

    fn deref(&self) -> &[T] {
        // Checked to cast when built: never empty by failure.
        let values = self.try_slice().unwrap_or_default();
        debug_assert_eq!(values.len(), self.len);
        values
    }
}

impl<T: Pod> std::ops::DerefMut for PageBuf<T> {
    fn deref_mut(&mut self) -> &mut [T] {
        let len = self.len;
        match &mut self.storage {
            Storage::Mapped { map, offset } => {
                let end = *offset + len * std::mem::size_of::<T>();
                match map.get_mut(*offset..end) {
                    Some(bytes) => bytemuck::try_cast_slice_mut(bytes).unwrap_or_default(),
                    None => &mut [],
                }
            }
            Storage::Heap(v) => v,
        }
    }
}

impl<T: Pod> Clone for PageBuf<T> {
    fn clone(&self) -> Self {
        let mut copy = Self::zeroed(self.len);
        copy.copy_from_slice(self);
        copy
    }
}

impl<T: Pod> std::fmt::Debug for PageBuf<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PageBuf")
            .field("len", &self.len)
            .field("mapped", &matches!(self.storage, Storage::Mapped { .. }))
            .finish()
    }
}

impl<T: Pod> From<&[T]> for PageBuf<T> {
    fn from(values: &[T]) -> Self {
        let mut buf = Self::zeroed(values.len());
        buf.copy_from_slice(values);
        buf
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn large_buffers_are_mapped_small_ones_not_and_both_hold_their_values() {
        let n = 752 * 480;
        let mut big = PageBuf::<f32>::zeroed(n);
        assert_eq!(big.len(), n);
        assert_eq!(big.is_mapped(), cfg!(target_os = "linux"));
        assert!(big.iter().all(|&v| v == 0.0));
        for (k, v) in big.iter_mut().enumerate() {
            *v = k as f32;
        }
        let copy = big.clone();
        assert!(copy.iter().enumerate().all(|(k, &v)| v == k as f32));
        let small = PageBuf::<[f32; 4]>::from(&[[1.0, 2.0, 3.0, 4.0]; 10][..]);
        assert!(!small.is_mapped());
        assert_eq!(small[9], [1.0, 2.0, 3.0, 4.0]);
        assert!(PageBuf::<u8>::zeroed(0).is_empty());
    }
}

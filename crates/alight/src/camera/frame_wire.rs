//! The simulator's rendered frames on its camera channel: each frame in datagrams of at most
//! 60 000 bytes of pixels behind a 32-byte header (little-endian: `ALFR`, frame id u32, chunk
//! u16, chunks u16, exposure on the vehicle's clock i64 ns, width u32, height u32, offset u32).
//! A frame is whole when every chunk of its id arrived; a newer id drops an unfinished one (a
//! lost datagram loses its frame, as a camera drops one). Anything else on the channel is not a
//! frame: refused, never a panic.

use image::GrayImage;

/// The datagram's first four bytes.
pub const MAGIC: [u8; 4] = *b"ALFR";
const HEADER: usize = 32;
const PAYLOAD: usize = 60_000;
/// The largest frame taken (pixels).
const MAX_PIXELS: usize = 4096 * 4096;

/// The datagrams of one frame.
pub fn chunks(id: u32, t_ns: i64, width: u32, height: u32, image: &[u8]) -> Vec<Vec<u8>> {
    let parts = image.chunks(PAYLOAD).count().max(1);
    image
        .chunks(PAYLOAD)
        .enumerate()
        .map(|(k, part)| {
            let mut d = Vec::with_capacity(HEADER + part.len());
            d.extend_from_slice(&MAGIC);
            d.extend_from_slice(&id.to_le_bytes());
            d.extend_from_slice(&(k as u16).to_le_bytes());
            d.extend_from_slice(&(parts as u16).to_le_bytes());
            d.extend_from_slice(&t_ns.to_le_bytes());
            d.extend_from_slice(&width.to_le_bytes());
            d.extend_from_slice(&height.to_le_bytes());
            d.extend_from_slice(&((k * PAYLOAD) as u32).to_le_bytes());
            d.extend_from_slice(part);
            d
        })
        .collect()
}

/// A frame being put together.
#[derive(Debug, Default)]
pub struct Reassembly {
    id: Option<u32>,
    t_ns: i64,
    size: (u32, u32),
    pixels: Vec<u8>,
    got: Vec<bool>,
}

fn u32_at(d: &[u8], at: usize) -> u32 {
    let mut b = [0u8; 4];
    b.copy_from_slice(&d[at..at + 4]);
    u32::from_le_bytes(b)
}

fn u16_at(d: &[u8], at: usize) -> u16 {
    u16::from_le_bytes([d[at], d[at + 1]])
}

impl Reassembly {
    /// Take a datagram: `Ok(Some(frame))` when it completes one, `Err` when it is not a frame
    /// chunk that makes sense (said why).
    pub fn take(&mut self, d: &[u8]) -> Result<Option<(i64, GrayImage)>, String> {
        if d.len() < HEADER || d[..4] != MAGIC {
            return Err("not a frame chunk".into());
        }
        let id = u32_at(d, 4);
        let (chunk, parts) = (usize::from(u16_at(d, 8)), usize::from(u16_at(d, 10)));
        let mut t = [0u8; 8];
        t.copy_from_slice(&d[12..20]);
        let t_ns = i64::from_le_bytes(t);
        let (w, h) = (u32_at(d, 20), u32_at(d, 24));
        let offset = u32_at(d, 28) as usize;
        let n = (w as usize).saturating_mul(h as usize);
        let part = &d[HEADER..];
        if n == 0 || n > MAX_PIXELS || parts == 0 || chunk >= parts || offset + part.len() > n {
            return Err(format!(
                "a frame chunk that does not fit: {w}×{h}, chunk {chunk} of {parts} at {offset}"
            ));
        }
        if self.id != Some(id) {
            self.id = Some(id);
            self.t_ns = t_ns;
            self.size = (w, h);
            self.pixels.clear();
            self.pixels.resize(n, 0);
            self.got.clear();
            self.got.resize(parts, false);
        }
        if self.size != (w, h) || self.got.len() != parts {
            return Err("a frame chunk that disagrees with its frame".into());
        }
        self.pixels[offset..offset + part.len()].copy_from_slice(part);
        self.got[chunk] = true;
        if self.got.iter().all(|g| *g) {
            self.id = None;
            let image = GrayImage::from_raw(w, h, std::mem::take(&mut self.pixels))
                .ok_or_else(|| "a frame of the wrong length".to_string())?;
            return Ok(Some((self.t_ns, image)));
        }
        Ok(None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_frame_crosses_in_chunks_and_garbage_is_refused() {
        let (w, h) = (752u32, 480u32);
        let image: Vec<u8> = (0..w * h).map(|i| (i % 251) as u8).collect();
        let parts = chunks(7, 123_456, w, h, &image);
        assert_eq!(parts.len(), 7);
        let mut r = Reassembly::default();
        for p in &parts[..6] {
            assert_eq!(r.take(p).unwrap(), None);
        }
        let (t, frame) = r.take(&parts[6]).unwrap().unwrap();
        assert_eq!(t, 123_456);
        assert_eq!(frame.as_raw(), &image);
        // A lost chunk loses its frame; the next frame still comes.
        let next = chunks(8, 1, w, h, &image);
        for p in &next[1..] {
            assert_eq!(r.take(p).unwrap(), None);
        }
        let again = chunks(9, 2, w, h, &image);
        let mut done = None;
        for p in &again {
            done = r.take(p).unwrap();
        }
        assert_eq!(done.unwrap().0, 2);
        assert!(r.take(b"{\"t_ns\":1}").is_err());
        let mut bad = parts[0].clone();
        bad[20..24].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(r.take(&bad).is_err());
        assert!(r.take(&parts[0][..10]).is_err());
    }
}

//! Border following of a binary image (Suzuki & Abe 1985, "Topological structural analysis of
//! digitized binary images by border following"), written from the paper's algorithm into
//! caller-owned buffers: the label image and every contour's points live in [`Contours`] and are
//! reused frame after frame, so tracing allocates nothing once the buffers have grown (imageproc's
//! `find_contours` allocates a label image and one vector per contour on every call).
//!
//! Output matches imageproc's: each border's pixels in tracing order, its type (outer border of a
//! foreground component, or border of a hole), and the index of its parent border.

use imageproc::contours::BorderType;
use imageproc::point::Point;

/// One traced border: a view into [`Contours`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contour<'a> {
    /// The border pixels in tracing order (x right, y down).
    pub points: &'a [Point<i32>],
    /// Outer border or hole border.
    pub border_type: BorderType,
    /// The enclosing border, if any (an index into the same [`Contours`]).
    pub parent: Option<usize>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Span {
    start: usize,
    end: usize,
    border_type: BorderType,
    parent: Option<usize>,
}

/// The borders of one binary image, with the buffers that trace them.
#[derive(Debug, Default)]
pub struct Contours {
    /// Labels, (w + 2) × (h + 2) with a background frame: 0 background, 1 unvisited foreground,
    /// ±NBD once a border passed (Suzuki & Abe's f).
    labels: Vec<i32>,
    points: Vec<Point<i32>>,
    spans: Vec<Span>,
}

/// The 8 neighbours, clockwise on screen (y down) starting east: (dx, dy).
const DIRS: [(isize, isize); 8] = [
    (1, 0),
    (1, 1),
    (0, 1),
    (-1, 1),
    (-1, 0),
    (-1, -1),
    (0, -1),
    (1, -1),
];

/// Borders reserved at construction (a busier frame grows the buffers once).
pub const RESERVED_BORDERS: usize = 16_384;

impl Contours {
    /// Buffers reserved for a `w × h` frame: the labels, border points for a quarter of its
    /// pixels, [`RESERVED_BORDERS`] borders.
    pub fn for_frame(w: usize, h: usize) -> Self {
        Contours {
            labels: Vec::with_capacity((w + 2) * (h + 2)),
            points: Vec::with_capacity(w * h / 4),
            spans: Vec::with_capacity(RESERVED_BORDERS),
        }
    }

    /// Number of borders.
    pub fn len(&self) -> usize {
        self.spans.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.spans.is_empty()
    }

    /// Border `i`.
    pub fn get(&self, i: usize) -> Contour<'_> {
        let s = self.spans[i];
        Contour {
            points: &self.points[s.start..s.end],
            border_type: s.border_type,
            parent: s.parent,
        }
    }

    /// All borders in tracing order (parents before their children).
    pub fn iter(&self) -> impl Iterator<Item = Contour<'_>> + '_ {
        (0..self.spans.len()).map(|i| self.get(i))
    }

    /// Trace every border of `image` (w × h, row-major, nonzero = foreground).
    pub fn trace(&mut self, image: &[u8], w: usize, h: usize) {
        let stride = w + 2;
        self.labels.clear();
        self.labels.resize(stride * (h + 2), 0);
        for y in 0..h {
            let row = &image[y * w..(y + 1) * w];
            let dst = &mut self.labels[(y + 1) * stride + 1..(y + 1) * stride + 1 + w];
            for (d, &v) in dst.iter_mut().zip(row) {
                *d = i32::from(v != 0);
            }
        }
        self.points.clear();
        self.spans.clear();
        let offsets = DIRS.map(|(dx, dy)| dy * stride as isize + dx);
        let mut nbd: i32 = 1;
        for y in 1..=h {
            // LNBD: the last border met on this row; 1 is the frame (a hole border, no parent).
            let mut lnbd: i32 = 1;
            let row = y * stride;
            let src = &image[(y - 1) * w..y * w];
            let mut x = 1;
            while x <= w {
                // Background runs are skipped 8 pixels at a time on the source image (a
                // background pixel is never relabelled, and only foreground pixels move LNBD).
                if x + 8 <= w + 1 {
                    let chunk = &src[x - 1..x + 7];
                    if chunk.iter().all(|&v| v == 0) {
                        x += 8;
                        continue;
                    }
                }
                let at = row + x;
                x += 1;
                let f = self.labels[at];
                if f == 0 {
                    continue;
                }
                let start = if f == 1 && self.labels[at - 1] == 0 {
                    Some((BorderType::Outer, 4usize)) // from the west neighbour
                } else if f >= 1 && self.labels[at + 1] == 0 {
                    if f > 1 {
                        lnbd = f;
                    }
                    Some((BorderType::Hole, 0usize)) // from the east neighbour
                } else {
                    None
                };
                if let Some((border_type, from)) = start {
                    nbd += 1;
                    // Table 1: a border of the same type as the last one met shares its parent;
                    // of the other type, it is its child.
                    let parent = if lnbd <= 1 {
                        None
                    } else {
                        let last = (lnbd - 2) as usize;
                        let s = self.spans[last];
                        if s.border_type == border_type {
                            s.parent
                        } else {
                            Some(last)
                        }
                    };
                    let begin = self.points.len();
                    self.follow(at, from, nbd, stride, &offsets);
                    self.spans.push(Span {
                        start: begin,
                        end: self.points.len(),
                        border_type,
                        parent,
                    });
                }
                let f = self.labels[at];
                if f != 1 {
                    lnbd = f.abs();
                }
            }
        }
    }

    /// Steps 3.1–3.5: follow the border through `start`, whose 0-neighbour is direction `from`.
    fn follow(&mut self, start: usize, from: usize, nbd: i32, stride: usize, offsets: &[isize; 8]) {
        let at = |i: usize, d: usize| (i as isize + offsets[d]) as usize;
        let push = |points: &mut Vec<Point<i32>>, i: usize| {
            points.push(Point::new((i % stride) as i32 - 1, (i / stride) as i32 - 1));
        };
        // 3.1: clockwise from `from` for the first nonzero neighbour.
        let Some(d1) = (0..8)
            .map(|k| (from + k) % 8)
            .find(|&d| self.labels[at(start, d)] != 0)
        else {
            self.labels[start] = -nbd;
            push(&mut self.points, start);
            return;
        };
        let first = at(start, d1);
        // 3.2: (i2, j2) = first, (i3, j3) = start.
        let (mut prev_dir_from_cur, mut cur) = (d1, start);
        loop {
            push(&mut self.points, cur);
            // 3.3: counterclockwise around cur, from the element after prev.
            let mut east_examined_zero = false;
            let mut next = cur;
            let mut next_dir = prev_dir_from_cur;
            for k in 1..=8 {
                let d = (prev_dir_from_cur + 8 - k) % 8;
                let n = at(cur, d);
                if self.labels[n] != 0 {
                    next = n;
                    next_dir = d;
                    break;
                }
                if d == 0 {
                    east_examined_zero = true;
                }
            }
            // 3.4
            if east_examined_zero {
                self.labels[cur] = -nbd;
            } else if self.labels[cur] == 1 {
                self.labels[cur] = nbd;
            }
            // 3.5
            if next == start && cur == first {
                break;
            }
            // The new (i2, j2) is cur, seen from next: the opposite direction.
            prev_dir_from_cur = (next_dir + 4) % 8;
            cur = next;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::GrayImage;
    use imageproc::contours::find_contours;

    fn lcg(state: &mut u64) -> u64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        *state >> 33
    }

    /// Same borders in the same order, same types and parents as imageproc, and the same cycle of
    /// points (imageproc may start a cycle at another of its points). Images must keep their
    /// outermost pixels background: imageproc does not pad the image, so it cannot start a
    /// border in the first column.
    fn assert_matches_imageproc(img: &[u8], w: usize, h: usize) {
        let gray = GrayImage::from_raw(w as u32, h as u32, img.to_vec()).unwrap();
        let reference = find_contours::<i32>(&gray);
        let mut ours = Contours::default();
        ours.trace(img, w, h);
        assert_eq!(ours.len(), reference.len());
        for (i, r) in reference.iter().enumerate() {
            let c = ours.get(i);
            assert_eq!(c.border_type, r.border_type, "contour {i}");
            assert_eq!(c.parent, r.parent, "contour {i}");
            let n = r.points.len();
            assert_eq!(c.points.len(), n, "contour {i}");
            let same_cycle = (0..n).any(|k| (0..n).all(|j| c.points[(j + k) % n] == r.points[j]));
            assert!(same_cycle, "contour {i}: {:?} vs {:?}", c.points, r.points);
        }
    }

    fn with_background_frame(mut img: Vec<u8>, w: usize, h: usize) -> Vec<u8> {
        for (i, v) in img.iter_mut().enumerate() {
            let (x, y) = (i % w, i / w);
            if x == 0 || y == 0 || x == w - 1 || y == h - 1 {
                *v = 0;
            }
        }
        img
    }

    #[test]
    fn matches_imageproc_on_random_blobs() {
        let (w, h) = (61, 47);
        let mut s = 7u64;
        for density in [5u64, 30, 50, 70, 95] {
            let img: Vec<u8> = (0..w * h)
                .map(|_| if lcg(&mut s) % 100 < density { 255 } else { 0 })
                .collect();
            assert_matches_imageproc(&with_background_frame(img, w, h), w, h);
        }
    }

    #[test]
    fn matches_imageproc_on_nested_rings() {
        let (w, h) = (80, 60);
        let img: Vec<u8> = (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f64 - 30.0, (i / w) as f64 - 25.0);
                let r = x.hypot(y);
                let on = (8.0..12.0).contains(&r) || (18.0..22.0).contains(&r) || r < 3.0;
                if on {
                    255
                } else {
                    0
                }
            })
            .collect();
        assert_matches_imageproc(&img, w, h);
        let mut c = Contours::default();
        c.trace(&img, w, h);
        // The ring at 8–12 px: an outer border with a hole child holding the centre disc.
        let holes = c
            .iter()
            .filter(|k| k.border_type == BorderType::Hole)
            .count();
        assert!(holes >= 2, "{holes}");
    }

    #[test]
    fn empty_full_and_single_pixel_images() {
        assert_matches_imageproc(&[0u8; 16 * 9], 16, 9);
        // The image border is background (padded): a full image is one outer border around it.
        let mut full = Contours::default();
        full.trace(&[255u8; 16 * 9], 16, 9);
        assert_eq!(full.len(), 1);
        assert_eq!(full.get(0).border_type, BorderType::Outer);
        assert_eq!(full.get(0).points.len(), 2 * (16 + 9) - 4);
        let mut one = [0u8; 16 * 9];
        one[3 * 16 + 5] = 255;
        assert_matches_imageproc(&one, 16, 9);
        let mut c = Contours::default();
        c.trace(&one, 16, 9);
        assert_eq!(c.len(), 1);
        assert_eq!(c.get(0).points, &[Point::new(5, 3)]);
    }
}

//! `model.png`, the icon FMI 2.0 allows at an FMU's root and tools show: a Kobuki seen from
//! above, heading right (+x), drawn here and written as a PNG without a compression crate
//! (zlib's stored blocks: the archive deflates it anyway).

/// Side of the square icon (px).
pub const SIZE: u32 = 64;

/// The icon's RGBA pixels, row by row, for `accent` (the navigator's and the plant's differ).
fn pixels(accent: [u8; 3]) -> Vec<[u8; 4]> {
    let c = (SIZE as f64 - 1.0) / 2.0;
    let mut px = vec![[0u8; 4]; (SIZE * SIZE) as usize];
    for y in 0..SIZE {
        for x in 0..SIZE {
            // Image rows run downward; the drawing's y runs upward.
            let (dx, dy) = (x as f64 - c, c - y as f64);
            let r = dx.hypot(dy);
            let a = dy.atan2(dx);
            let p = &mut px[(y * SIZE + x) as usize];
            if r <= 29.5 {
                *p = [58, 58, 58, 255]; // the body
            }
            if (25.0..=29.5).contains(&r) && a.abs() < 1.1 {
                *p = [accent[0], accent[1], accent[2], 255]; // the bumper, ahead
            }
            if r <= 7.5 {
                *p = [20, 20, 20, 255]; // the lidar
            }
            if r <= 2.5 {
                *p = [235, 235, 235, 255];
            }
            // The heading: a wedge from the lidar toward the bumper.
            if (9.0..=22.0).contains(&dx) && dy.abs() <= (22.0 - dx) * 0.45 {
                *p = [accent[0], accent[1], accent[2], 255];
            }
        }
    }
    px
}

/// CRC-32 (ISO-HDLC), as PNG chunks use it.
fn crc32(bytes: &[u8]) -> u32 {
    let mut c = 0xffff_ffffu32;
    for &b in bytes {
        c ^= u32::from(b);
        for _ in 0..8 {
            c = if c & 1 != 0 {
                0xedb8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
    }
    !c
}

/// Adler-32, as zlib streams end with it.
fn adler32(bytes: &[u8]) -> u32 {
    let (mut a, mut b) = (1u32, 0u32);
    for &x in bytes {
        a = (a + u32::from(x)) % 65521;
        b = (b + a) % 65521;
    }
    (b << 16) | a
}

/// `bytes` as a zlib stream of stored (uncompressed) blocks.
fn zlib_stored(bytes: &[u8]) -> Vec<u8> {
    let mut out = vec![0x78, 0x01];
    let mut chunks = bytes.chunks(65_535).peekable();
    if chunks.peek().is_none() {
        out.extend_from_slice(&[1, 0, 0, 0xff, 0xff]);
    }
    while let Some(c) = chunks.next() {
        out.push(u8::from(chunks.peek().is_none()));
        let n = c.len() as u16;
        out.extend_from_slice(&n.to_le_bytes());
        out.extend_from_slice(&(!n).to_le_bytes());
        out.extend_from_slice(c);
    }
    out.extend_from_slice(&adler32(bytes).to_be_bytes());
    out
}

fn chunk(out: &mut Vec<u8>, kind: &[u8; 4], data: &[u8]) {
    out.extend_from_slice(&(data.len() as u32).to_be_bytes());
    let start = out.len();
    out.extend_from_slice(kind);
    out.extend_from_slice(data);
    let crc = crc32(&out[start..]);
    out.extend_from_slice(&crc.to_be_bytes());
}

/// The icon as PNG bytes (8-bit RGBA, no interlace), with the bumper and heading in
/// `accent`.
pub fn png(accent: [u8; 3]) -> Vec<u8> {
    let mut raw = Vec::with_capacity((SIZE * (4 * SIZE + 1)) as usize);
    for row in pixels(accent).chunks(SIZE as usize) {
        raw.push(0); // filter: none
        for p in row {
            raw.extend_from_slice(p);
        }
    }
    let mut out = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut ihdr = Vec::new();
    ihdr.extend_from_slice(&SIZE.to_be_bytes());
    ihdr.extend_from_slice(&SIZE.to_be_bytes());
    ihdr.extend_from_slice(&[8, 6, 0, 0, 0]);
    chunk(&mut out, b"IHDR", &ihdr);
    chunk(&mut out, b"IDAT", &zlib_stored(&raw));
    chunk(&mut out, b"IEND", &[]);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_png_is_well_formed() {
        let p = png([0, 150, 80]);
        assert_eq!(&p[..8], b"\x89PNG\r\n\x1a\n");
        // Walk the chunks: every CRC holds, and IHDR, IDAT, IEND come in order.
        let mut at = 8;
        let mut kinds = Vec::new();
        while at < p.len() {
            let n = u32::from_be_bytes(p[at..at + 4].try_into().unwrap()) as usize;
            let body = &p[at + 4..at + 8 + n];
            let crc = u32::from_be_bytes(p[at + 8 + n..at + 12 + n].try_into().unwrap());
            assert_eq!(crc32(body), crc);
            kinds.push(String::from_utf8_lossy(&body[..4]).to_string());
            if &body[..4] == b"IDAT" {
                let z = &body[4..];
                let raw_len = (SIZE * (4 * SIZE + 1)) as usize;
                assert_eq!(z.len(), 2 + 5 + raw_len + 4, "one stored block");
                let raw = &z[7..7 + raw_len];
                let adler = u32::from_be_bytes(z[z.len() - 4..].try_into().unwrap());
                assert_eq!(adler32(raw), adler);
                assert!(raw.chunks(4 * SIZE as usize + 1).all(|r| r[0] == 0));
            }
            at += 12 + n;
        }
        assert_eq!(kinds, ["IHDR", "IDAT", "IEND"]);
        // Known values: CRC-32 and Adler-32 of "123456789".
        assert_eq!(crc32(b"123456789"), 0xcbf4_3926);
        assert_eq!(adler32(b"Wikipedia"), 0x11e6_0398);
    }
}

//! 64-bit FNV-1a: a stable hash (the same on every run, machine and build)
//! for fingerprints, output checks and host ids. Not a cryptographic hash.

/// FNV-1a of `bytes`.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h = Fnv::new();
    h.write(bytes);
    h.0
}

/// An FNV-1a hasher fed in parts, each part ended by a separator so that
/// `("ab", "c")` and `("a", "bc")` differ.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Fnv(u64);

const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
const PRIME: u64 = 0x0000_0100_0000_01b3;

impl Default for Fnv {
    fn default() -> Self {
        Fnv::new()
    }
}

impl Fnv {
    /// The empty hash.
    pub fn new() -> Fnv {
        Fnv(OFFSET)
    }

    /// Feed bytes (no separator: a stream written piece by piece).
    pub fn write(&mut self, bytes: &[u8]) {
        for &x in bytes {
            self.0 ^= u64::from(x);
            self.0 = self.0.wrapping_mul(PRIME);
        }
    }

    /// Feed one part, then a separator.
    pub fn part(&mut self, bytes: &[u8]) {
        self.write(bytes);
        self.0 ^= 0xff;
        self.0 = self.0.wrapping_mul(PRIME);
    }

    /// The hash as 16 hex digits.
    pub fn hex(&self) -> String {
        format!("{:016x}", self.0)
    }
}

impl std::io::Write for Fnv {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        Fnv::write(self, buf);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_values_and_separated_parts() {
        // The published FNV-1a 64 test vectors.
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a(b"foobar"), 0x8594_4171_f739_67e8);
        let (mut a, mut b) = (Fnv::new(), Fnv::new());
        a.part(b"ab");
        a.part(b"c");
        b.part(b"a");
        b.part(b"bc");
        assert_ne!(a.hex(), b.hex());
    }
}

//! The stable hash of spec texts and build stamps.

/// FNV-1a 64-bit hash (stable across platforms and Rust versions): `h ← (h ⊕ byte) · p` for
/// every byte, from the offset basis `0xcbf29ce484222325`, with the prime
/// `p = 0x100000001b3`.
pub fn fnv1a(bytes: impl AsRef<[u8]>) -> u64 {
    let mut h: u64 = 0xcbf29ce484222325;
    for b in bytes.as_ref() {
        h ^= *b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    h
}

#[cfg(test)]
mod tests {
    use super::fnv1a;

    #[test]
    fn known_values() {
        // Reference values of FNV-1a 64 from its authors' test suite
        // (http://www.isthe.com/chongo/src/fnv/test_fnv.c): "" and "a".
        assert_eq!(fnv1a(""), 0xcbf29ce484222325);
        assert_eq!(fnv1a("a"), 0xaf63dc4c8601ec8c);
        assert_eq!(fnv1a(b"a".as_slice()), fnv1a(String::from("a")));
    }
}

//! Seed mixing shared by every seeded part of gracht (planner noise, experiments, splits), so
//! that one definition decides every derived seed.

/// SplitMix64's finaliser: a well-mixed seed from any integer.
pub fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// FNV-1a of a string (stable across platforms and versions, unlike `DefaultHasher`).
pub fn fnv(s: &str) -> u64 {
    s.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ b as u64).wrapping_mul(0x100_0000_01b3)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_values() {
        // SplitMix64 of 0 (the first output of the reference generator seeded with 0).
        assert_eq!(splitmix(0), 0xE220_A839_7B1D_CDAF);
        // FNV-1a test vector.
        assert_eq!(fnv("a"), 0xaf63_dc4c_8601_ec8c);
    }
}

//! Deterministic GUIDs.
//!
//! The GUID is the 128-bit FNV-1a hash of the canonical XML ([`ModelDescription::to_xml_string`]
//! of the description with `guid=""` and without `generationDateAndTime`), formatted as
//! an RFC 9562 version-8 ("custom") UUID in braces: `{xxxxxxxx-xxxx-8xxx-yxxx-xxxxxxxxxxxx}`.
//! Any change to the table or the metadata (except the generation timestamp) changes
//! it; the same inputs give the same GUID on every run and platform.

use crate::error::Error;
use crate::model::ModelDescription;

const FNV_OFFSET_BASIS: u128 = 0x6c62_272e_07bb_0142_62b8_2175_6295_c58d;
const FNV_PRIME: u128 = 0x0000_0000_0100_0000_0000_0000_0000_013b;

/// 128-bit FNV-1a of `bytes`.
pub fn fnv1a_128(bytes: &[u8]) -> u128 {
    bytes.iter().fold(FNV_OFFSET_BASIS, |h, &b| {
        (h ^ u128::from(b)).wrapping_mul(FNV_PRIME)
    })
}

/// Formats a 128-bit hash as `{8-4-4-4-12}` lower-case hex, with the UUID version (8)
/// and variant (`10`) bits set.
pub fn format_guid(hash: u128) -> String {
    let mut b = hash.to_be_bytes();
    b[6] = (b[6] & 0x0f) | 0x80;
    b[8] = (b[8] & 0x3f) | 0x80;
    let h: String = b.iter().map(|x| format!("{x:02x}")).collect();
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &h[0..8],
        &h[8..12],
        &h[12..16],
        &h[16..20],
        &h[20..32]
    )
}

impl ModelDescription {
    /// The GUID stored in the description (pass this to the FMU binary, which must
    /// compare it with the `fmuGUID` argument of `fmi2Instantiate`).
    pub fn guid(&self) -> &str {
        &self.guid
    }

    /// Recomputes the content GUID (ignores the stored `guid` and
    /// `generationDateAndTime`). For a description built by
    /// [`ModelDescription::from_table`] this equals [`Self::guid`].
    pub fn compute_guid(&self) -> Result<String, Error> {
        let mut canonical = self.clone();
        canonical.guid.clear();
        canonical.generation_date_and_time = None;
        let xml = canonical.to_xml_string()?;
        Ok(format_guid(fnv1a_128(xml.as_bytes())))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv_reference_values() {
        // Reference values of 128-bit FNV-1a.
        assert_eq!(fnv1a_128(b""), FNV_OFFSET_BASIS);
        assert_eq!(fnv1a_128(b"a"), 0xd228cb696f1a8caf78912b704e4a8964);
    }

    #[test]
    fn guid_format() {
        let g = format_guid(0);
        assert_eq!(g, "{00000000-0000-8000-8000-000000000000}");
        let g = format_guid(u128::MAX);
        assert_eq!(g, "{ffffffff-ffff-8fff-bfff-ffffffffffff}");
    }
}

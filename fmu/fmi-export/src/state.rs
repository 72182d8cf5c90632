//! Helpers for serialized FMU states: a versioned header and little-endian field codecs.
//!
//! Layout written by [`encode`]: `magic (4 bytes) | version (u32 LE) | payload length (u64 LE) |
//! payload`. [`decode`] rejects a wrong magic, a different version and a wrong length with an
//! error message that says which, so a state saved by another model or another build of the
//! format is refused instead of misread.

use crate::model::ModelError;

const HEADER_LEN: usize = 4 + 4 + 8;

/// Wrap `payload` in a header.
pub fn encode(magic: [u8; 4], version: u32, payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(HEADER_LEN + payload.len());
    out.extend_from_slice(&magic);
    out.extend_from_slice(&version.to_le_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(payload);
    out
}

/// Check the header written by [`encode`] and return the payload.
pub fn decode(magic: [u8; 4], version: u32, bytes: &[u8]) -> Result<&[u8], ModelError> {
    if bytes.len() < HEADER_LEN {
        return Err(ModelError::error(format!(
            "serialized state too short: {} bytes, header alone is {HEADER_LEN}",
            bytes.len()
        )));
    }
    if bytes[..4] != magic {
        return Err(ModelError::error(format!(
            "serialized state has magic {:?}, expected {:?} (state of another model?)",
            String::from_utf8_lossy(&bytes[..4]),
            String::from_utf8_lossy(&magic)
        )));
    }
    let v = u32::from_le_bytes(bytes[4..8].try_into().expect("4 bytes"));
    if v != version {
        return Err(ModelError::error(format!(
            "serialized state has format version {v}, this FMU reads version {version}"
        )));
    }
    let len = u64::from_le_bytes(bytes[8..16].try_into().expect("8 bytes"));
    let payload = &bytes[HEADER_LEN..];
    if len != payload.len() as u64 {
        return Err(ModelError::error(format!(
            "serialized state payload is {} bytes, header says {len}",
            payload.len()
        )));
    }
    Ok(payload)
}

/// Appends little-endian fields to a byte buffer.
#[derive(Debug, Default, Clone)]
pub struct ByteWriter {
    pub buf: Vec<u8>,
}

impl ByteWriter {
    pub fn new() -> Self {
        Self::default()
    }
    pub fn f64(&mut self, v: f64) -> &mut Self {
        self.buf.extend_from_slice(&v.to_bits().to_le_bytes());
        self
    }
    pub fn u64(&mut self, v: u64) -> &mut Self {
        self.buf.extend_from_slice(&v.to_le_bytes());
        self
    }
    pub fn u32(&mut self, v: u32) -> &mut Self {
        self.buf.extend_from_slice(&v.to_le_bytes());
        self
    }
    pub fn i32(&mut self, v: i32) -> &mut Self {
        self.buf.extend_from_slice(&v.to_le_bytes());
        self
    }
    pub fn u8(&mut self, v: u8) -> &mut Self {
        self.buf.push(v);
        self
    }
    pub fn bool(&mut self, v: bool) -> &mut Self {
        self.u8(v as u8)
    }
    /// Length-prefixed bytes.
    pub fn bytes(&mut self, v: &[u8]) -> &mut Self {
        self.u64(v.len() as u64);
        self.buf.extend_from_slice(v);
        self
    }
    pub fn str(&mut self, v: &str) -> &mut Self {
        self.bytes(v.as_bytes())
    }
    pub fn finish(self) -> Vec<u8> {
        self.buf
    }
}

/// Reads what [`ByteWriter`] wrote; every read fails cleanly on truncated input.
#[derive(Debug, Clone)]
pub struct ByteReader<'a> {
    data: &'a [u8],
    pos: usize,
}

impl<'a> ByteReader<'a> {
    pub fn new(data: &'a [u8]) -> Self {
        Self { data, pos: 0 }
    }
    fn take(&mut self, n: usize) -> Result<&'a [u8], ModelError> {
        let end = self
            .pos
            .checked_add(n)
            .filter(|&e| e <= self.data.len())
            .ok_or_else(|| {
                ModelError::error(format!(
                    "serialized state truncated: need {n} bytes at offset {}, have {}",
                    self.pos,
                    self.data.len() - self.pos
                ))
            })?;
        let s = &self.data[self.pos..end];
        self.pos = end;
        Ok(s)
    }
    fn array<const N: usize>(&mut self) -> Result<[u8; N], ModelError> {
        Ok(self.take(N)?.try_into().expect("length checked"))
    }
    pub fn f64(&mut self) -> Result<f64, ModelError> {
        Ok(f64::from_bits(u64::from_le_bytes(self.array()?)))
    }
    pub fn u64(&mut self) -> Result<u64, ModelError> {
        Ok(u64::from_le_bytes(self.array()?))
    }
    pub fn u32(&mut self) -> Result<u32, ModelError> {
        Ok(u32::from_le_bytes(self.array()?))
    }
    pub fn i32(&mut self) -> Result<i32, ModelError> {
        Ok(i32::from_le_bytes(self.array()?))
    }
    pub fn u8(&mut self) -> Result<u8, ModelError> {
        Ok(self.array::<1>()?[0])
    }
    pub fn bool(&mut self) -> Result<bool, ModelError> {
        match self.u8()? {
            0 => Ok(false),
            1 => Ok(true),
            b => Err(ModelError::error(format!(
                "serialized state: invalid bool byte {b} at offset {}",
                self.pos - 1
            ))),
        }
    }
    pub fn bytes(&mut self) -> Result<&'a [u8], ModelError> {
        let n = self.u64()?;
        let n = usize::try_from(n)
            .map_err(|_| ModelError::error("serialized state: length overflow"))?;
        self.take(n)
    }
    pub fn str(&mut self) -> Result<&'a str, ModelError> {
        std::str::from_utf8(self.bytes()?)
            .map_err(|_| ModelError::error("serialized state: string is not UTF-8"))
    }
    /// Error unless every byte was consumed.
    pub fn finish(self) -> Result<(), ModelError> {
        if self.pos == self.data.len() {
            Ok(())
        } else {
            Err(ModelError::error(format!(
                "serialized state has {} trailing bytes",
                self.data.len() - self.pos
            )))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip() {
        let mut w = ByteWriter::new();
        w.f64(-0.0)
            .f64(f64::NAN)
            .u64(7)
            .u32(3)
            .i32(-5)
            .bool(true)
            .str("hé");
        let bytes = encode(*b"TEST", 2, &w.finish());
        let p = decode(*b"TEST", 2, &bytes).unwrap();
        let mut r = ByteReader::new(p);
        assert_eq!(r.f64().unwrap().to_bits(), (-0.0f64).to_bits());
        assert_eq!(r.f64().unwrap().to_bits(), f64::NAN.to_bits());
        assert_eq!(r.u64().unwrap(), 7);
        assert_eq!(r.u32().unwrap(), 3);
        assert_eq!(r.i32().unwrap(), -5);
        assert!(r.bool().unwrap());
        assert_eq!(r.str().unwrap(), "hé");
        r.finish().unwrap();
    }

    #[test]
    fn header_mismatches() {
        let bytes = encode(*b"TEST", 2, b"abc");
        assert!(decode(*b"TEST", 3, &bytes)
            .unwrap_err()
            .message
            .contains("version 2"));
        assert!(decode(*b"OTHR", 2, &bytes)
            .unwrap_err()
            .message
            .contains("magic"));
        assert!(decode(*b"TEST", 2, &bytes[..bytes.len() - 1])
            .unwrap_err()
            .message
            .contains("header says"));
        assert!(decode(*b"TEST", 2, &bytes[..5])
            .unwrap_err()
            .message
            .contains("too short"));
    }

    #[test]
    fn truncated_and_trailing() {
        let mut r = ByteReader::new(&[1, 2, 3]);
        assert!(r.u32().is_err());
        let mut r = ByteReader::new(&[1, 2]);
        r.u8().unwrap();
        assert!(r.finish().is_err());
        let mut r = ByteReader::new(&[255, 255, 255, 255, 255, 255, 255, 255]);
        assert!(r.bytes().is_err());
    }
}

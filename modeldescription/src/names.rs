//! Variable-name checks for the FMI 2.0 naming conventions (section 2.2.9).

use crate::model::NamingConvention;

/// Checks `name` against `convention`; `Err` carries a human-readable reason.
///
/// `structured` grammar (EBNF of the standard):
/// ```text
/// name       = identifier | "der(" identifier ["," unsignedInteger] ")"
/// identifier = B-name [arrayIndices] {"." B-name [arrayIndices]}
/// B-name     = nondigit {digit | nondigit} | Q-name
/// Q-name     = "'" (Q-char | escape) {Q-char | escape} "'"
/// arrayIndices = "[" unsignedInteger {"," unsignedInteger} "]"
/// ```
pub fn check_name(name: &str, convention: NamingConvention) -> Result<(), String> {
    if name.is_empty() {
        return Err("the name is empty".into());
    }
    match convention {
        NamingConvention::Flat => {
            if let Some(c) = name.chars().find(|c| matches!(c, '\r' | '\n' | '\t')) {
                return Err(format!(
                    "flat names must not contain U+{:04X}",
                    u32::from(c)
                ));
            }
            Ok(())
        }
        NamingConvention::Structured => {
            let mut p = Parser {
                s: name.as_bytes(),
                i: 0,
            };
            p.name()?;
            if p.i != p.s.len() {
                return Err(format!(
                    "unexpected character at byte {} for naming convention \"structured\"",
                    p.i
                ));
            }
            Ok(())
        }
    }
}

struct Parser<'a> {
    s: &'a [u8],
    i: usize,
}

impl Parser<'_> {
    fn peek(&self) -> Option<u8> {
        self.s.get(self.i).copied()
    }

    fn eat(&mut self, c: u8) -> bool {
        if self.peek() == Some(c) {
            self.i += 1;
            true
        } else {
            false
        }
    }

    fn expect(&mut self, c: u8) -> Result<(), String> {
        if self.eat(c) {
            Ok(())
        } else {
            Err(format!("expected `{}` at byte {}", c as char, self.i))
        }
    }

    fn name(&mut self) -> Result<(), String> {
        if self.s.starts_with(b"der(") {
            self.i = 4;
            self.identifier()?;
            if self.eat(b',') {
                self.unsigned()?;
            }
            self.expect(b')')
        } else {
            self.identifier()
        }
    }

    fn identifier(&mut self) -> Result<(), String> {
        loop {
            self.bname()?;
            if self.peek() == Some(b'[') {
                self.array_indices()?;
            }
            if !self.eat(b'.') {
                return Ok(());
            }
        }
    }

    fn bname(&mut self) -> Result<(), String> {
        match self.peek() {
            Some(b'\'') => self.qname(),
            Some(c) if c == b'_' || c.is_ascii_alphabetic() => {
                while matches!(self.peek(), Some(c) if c == b'_' || c.is_ascii_alphanumeric()) {
                    self.i += 1;
                }
                Ok(())
            }
            _ => Err(format!(
                "expected a letter, `_` or `'` at byte {} (names start with a non-digit)",
                self.i
            )),
        }
    }

    fn qname(&mut self) -> Result<(), String> {
        self.expect(b'\'')?;
        let start = self.i;
        loop {
            match self.peek() {
                None => return Err("unterminated quoted name".into()),
                Some(b'\'') => break,
                Some(b'\\') => {
                    self.i += 1;
                    match self.peek() {
                        Some(
                            b'\'' | b'"' | b'?' | b'\\' | b'a' | b'b' | b'f' | b'n' | b'r' | b't'
                            | b'v',
                        ) => self.i += 1,
                        _ => return Err(format!("invalid escape at byte {}", self.i)),
                    }
                }
                Some(c)
                    if c.is_ascii_alphanumeric()
                        || b"_!#$%&()*+,-./:;<>=?@[]^{}|~ ".contains(&c) =>
                {
                    self.i += 1
                }
                Some(_) => {
                    return Err(format!(
                        "illegal character in quoted name at byte {}",
                        self.i
                    ))
                }
            }
        }
        if self.i == start {
            return Err("empty quoted name".into());
        }
        self.expect(b'\'')
    }

    fn array_indices(&mut self) -> Result<(), String> {
        self.expect(b'[')?;
        self.unsigned()?;
        while self.eat(b',') {
            self.unsigned()?;
        }
        self.expect(b']')
    }

    fn unsigned(&mut self) -> Result<(), String> {
        let start = self.i;
        while matches!(self.peek(), Some(c) if c.is_ascii_digit()) {
            self.i += 1;
        }
        if self.i == start {
            Err(format!("expected an unsigned integer at byte {}", self.i))
        } else {
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn structured_names() {
        let ok = [
            "x",
            "tip_position[1]",
            "a.b[1,2].c",
            "der(x)",
            "der(body.v[3],2)",
            "'quoted name!'",
            "_x1",
        ];
        for n in ok {
            check_name(n, NamingConvention::Structured).unwrap_or_else(|e| panic!("{n}: {e}"));
        }
        let bad = [
            "", "1x", "a..b", "a[]", "a[1", "der(x", "a b", "a.", "''", "x[-1]",
        ];
        for n in bad {
            assert!(check_name(n, NamingConvention::Structured).is_err(), "{n}");
        }
        assert!(check_name("a b", NamingConvention::Flat).is_ok());
        assert!(check_name("a\nb", NamingConvention::Flat).is_err());
    }
}

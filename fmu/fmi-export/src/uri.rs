//! Decoding of `fmuResourceLocation` (a `file` URI) into a local path.

use std::path::PathBuf;

/// Decode a resource-location URI into a directory path.
///
/// Accepted forms (scheme case-insensitive): `file:/path`, `file:///path`,
/// `file://localhost/path`, each percent-encoded or not (`%20` → space; any `%XX` with two hex
/// digits; non-ASCII bytes after decoding are taken as UTF-8 on non-Unix and as raw bytes on Unix).
/// On Windows `file:///C:/dir` gives `C:/dir`. Rejected: other schemes, other hosts
/// (`file://server/share`), relative paths, malformed `%` escapes and encoded NUL bytes.
pub fn resource_dir_from_uri(uri: &str) -> Result<PathBuf, String> {
    let rest = match uri.get(..5) {
        Some(s) if s.eq_ignore_ascii_case("file:") => &uri[5..],
        _ => return Err(format!("not a file URI: \"{uri}\"")),
    };
    let path = if let Some(after) = rest.strip_prefix("//") {
        // authority present: must be empty or localhost
        let slash = after
            .find('/')
            .ok_or_else(|| format!("file URI without a path: \"{uri}\""))?;
        let host = &after[..slash];
        if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
            return Err(format!(
                "file URI with remote host \"{host}\" is not supported: \"{uri}\""
            ));
        }
        &after[slash..]
    } else if rest.starts_with('/') {
        rest
    } else {
        return Err(format!("file URI with a relative path: \"{uri}\""));
    };
    let bytes = percent_decode(path).map_err(|e| format!("{e} in \"{uri}\""))?;
    bytes_to_path(bytes).map_err(|e| format!("{e} in \"{uri}\""))
}

fn percent_decode(s: &str) -> Result<Vec<u8>, String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = b
                .get(i + 1..i + 3)
                .and_then(|h| std::str::from_utf8(h).ok())
                .and_then(|h| u8::from_str_radix(h, 16).ok())
                .filter(|_| b[i + 1].is_ascii_hexdigit() && b[i + 2].is_ascii_hexdigit())
                .ok_or_else(|| format!("malformed percent escape at byte {i}"))?;
            if hex == 0 {
                return Err("encoded NUL byte".into());
            }
            out.push(hex);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    Ok(out)
}

#[cfg(unix)]
fn bytes_to_path(bytes: Vec<u8>) -> Result<PathBuf, String> {
    use std::os::unix::ffi::OsStringExt;
    Ok(PathBuf::from(std::ffi::OsString::from_vec(bytes)))
}

#[cfg(not(unix))]
fn bytes_to_path(bytes: Vec<u8>) -> Result<PathBuf, String> {
    let s = String::from_utf8(bytes).map_err(|_| "path is not UTF-8".to_string())?;
    // "/C:/dir" -> "C:/dir"
    let b = s.as_bytes();
    let s = if b.len() >= 3 && b[0] == b'/' && b[1].is_ascii_alphabetic() && b[2] == b':' {
        s[1..].to_string()
    } else {
        s
    };
    Ok(PathBuf::from(s))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ok(uri: &str) -> PathBuf {
        resource_dir_from_uri(uri).unwrap_or_else(|e| panic!("{uri}: {e}"))
    }

    #[test]
    fn accepted_forms() {
        let want = PathBuf::from("/tmp/fmu/resources/");
        assert_eq!(ok("file:/tmp/fmu/resources/"), want);
        assert_eq!(ok("file:///tmp/fmu/resources/"), want);
        assert_eq!(ok("file://localhost/tmp/fmu/resources/"), want);
        assert_eq!(ok("FILE://LocalHost/tmp/fmu/resources/"), want);
        assert_eq!(
            ok("file:///tmp/fmu/resources"),
            PathBuf::from("/tmp/fmu/resources")
        );
    }

    #[test]
    fn percent_encoding() {
        assert_eq!(
            ok("file:///tmp/my%20dir/res"),
            PathBuf::from("/tmp/my dir/res")
        );
        assert_eq!(ok("file:/tmp/a%2fb"), PathBuf::from("/tmp/a/b"));
        assert_eq!(ok("file:///tmp/100%25"), PathBuf::from("/tmp/100%"));
        assert_eq!(ok("file:///tmp/%C3%A9t%C3%A9"), PathBuf::from("/tmp/été"));
        // unencoded non-ASCII and spaces are tolerated
        assert_eq!(
            ok("file:///tmp/my dir/été"),
            PathBuf::from("/tmp/my dir/été")
        );
    }

    #[test]
    fn rejected_forms() {
        for bad in [
            "",
            "/tmp/x",
            "http://localhost/tmp",
            "file://server/share/x",
            "file:relative/path",
            "file://localhost",
            "file:///tmp/%2",
            "file:///tmp/%zz",
            "file:///tmp/%+1",
            "file:///tmp/%00x",
        ] {
            assert!(resource_dir_from_uri(bad).is_err(), "{bad} accepted");
        }
    }
}

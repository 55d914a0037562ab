//! The versioned checkpoint header: magic, format version, the engine parameters serialised
//! field by field (config key, type tag, value) from the schema, and named run fields (droplet
//! count, box size, clocks). The state that follows the header is the caller's.
//!
//! Layout (integers little-endian):
//!
//! ```text
//! b"RDCK" + 4 ASCII digits of the format version ("0002")
//! u64  length of the rest of the header in bytes
//! u32  number of parameters, then each:  u16 name length, name, u8 tag, value
//!        tag 1: i64   tag 2: f64 (bits)   tag 3: u32 length + UTF-8
//! u32  number of run fields, then each:  u16 name length, name, u64
//! ```
//!
//! Format 1 (`RDCK0001` followed by the parameters' `Debug` text) is refused with a message
//! naming both versions, as is any version other than [`FORMAT_VERSION`].

use crate::error::{Error, Result};
use crate::params::{Params, Value};

/// The first four bytes of every checkpoint.
pub const MAGIC: &[u8; 4] = b"RDCK";
/// The format this build writes and reads.
pub const FORMAT_VERSION: u32 = 2;

const TAG_INT: u8 = 1;
const TAG_FLOAT: u8 = 2;
const TAG_STR: u8 = 3;

/// A decoded header.
#[derive(Debug, Clone, PartialEq)]
pub struct Header {
    pub version: u32,
    /// The engine parameters by config key, in the order written.
    pub params: Vec<(String, Value)>,
    /// Named run fields (e.g. "n", "box_w", "box_h", "step", "relax_steps").
    pub run: Vec<(String, u64)>,
}

fn bad(msg: impl Into<String>) -> Error {
    Error::Checkpoint(msg.into())
}

fn put_name(out: &mut Vec<u8>, name: &str) {
    out.extend_from_slice(&(name.len() as u16).to_le_bytes());
    out.extend_from_slice(name.as_bytes());
}

/// The header for `params` and the run fields, ready to be followed by the state.
pub fn encode_header(params: &Params, run: &[(&str, u64)]) -> Vec<u8> {
    let mut body = Vec::with_capacity(512);
    let fields = params.fields();
    body.extend_from_slice(&(fields.len() as u32).to_le_bytes());
    for (name, v) in &fields {
        put_name(&mut body, name);
        match v {
            Value::Int(i) => {
                body.push(TAG_INT);
                body.extend_from_slice(&i.to_le_bytes());
            }
            Value::Float(x) => {
                body.push(TAG_FLOAT);
                body.extend_from_slice(&x.to_bits().to_le_bytes());
            }
            Value::Str(s) => {
                body.push(TAG_STR);
                body.extend_from_slice(&(s.len() as u32).to_le_bytes());
                body.extend_from_slice(s.as_bytes());
            }
            // Params::fields yields ints, floats and strings only
            other => unreachable!("engine field {name} has a list or no value: {other:?}"),
        }
    }
    body.extend_from_slice(&(run.len() as u32).to_le_bytes());
    for (name, v) in run {
        put_name(&mut body, name);
        body.extend_from_slice(&v.to_le_bytes());
    }
    let mut out = Vec::with_capacity(16 + body.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(format!("{FORMAT_VERSION:04}").as_bytes());
    out.extend_from_slice(&(body.len() as u64).to_le_bytes());
    out.extend_from_slice(&body);
    out
}

struct Reader<'a> {
    data: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8]> {
        let end = self.pos.checked_add(n).ok_or_else(|| bad("truncated"))?;
        let s = self
            .data
            .get(self.pos..end)
            .ok_or_else(|| bad("truncated"))?;
        self.pos = end;
        Ok(s)
    }
    fn u8(&mut self) -> Result<u8> {
        Ok(self.take(1)?[0])
    }
    fn u16(&mut self) -> Result<u16> {
        Ok(u16::from_le_bytes(self.take(2)?.try_into().unwrap()))
    }
    fn u32(&mut self) -> Result<u32> {
        Ok(u32::from_le_bytes(self.take(4)?.try_into().unwrap()))
    }
    fn u64(&mut self) -> Result<u64> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().unwrap()))
    }
    fn text(&mut self, n: usize) -> Result<String> {
        String::from_utf8(self.take(n)?.to_vec()).map_err(|_| bad("corrupt header (bad name)"))
    }
}

/// Decode the header at the start of `data`; returns it and the number of bytes it took. A
/// file of another format version is refused, naming the version found and the one expected.
pub fn decode_header(data: &[u8]) -> Result<(Header, usize)> {
    let mut r = Reader { data, pos: 0 };
    let magic = r.take(8)?;
    if &magic[..4] != MAGIC {
        return Err(bad("not a rustdrops checkpoint (bad magic)"));
    }
    let digits = &magic[4..];
    let version: u32 = std::str::from_utf8(digits)
        .ok()
        .filter(|s| s.bytes().all(|b| b.is_ascii_digit()))
        .and_then(|s| s.parse().ok())
        .ok_or_else(|| bad("not a rustdrops checkpoint (bad magic: no format version)"))?;
    if version != FORMAT_VERSION {
        let who = if version < FORMAT_VERSION {
            "an older"
        } else {
            "a newer"
        };
        return Err(bad(format!(
            "format version {version} (written by {who} rustdrops), this build reads version \
             {FORMAT_VERSION} only; rerun from the start or resume with the rustdrops that wrote it"
        )));
    }
    let len = r.u64()? as usize;
    let start = r.pos;
    r.take(len)?; // the whole header is there
    r.pos = start;
    let np = r.u32()? as usize;
    let mut params = Vec::with_capacity(np.min(256));
    for _ in 0..np {
        let nl = r.u16()? as usize;
        let name = r.text(nl)?;
        let v = match r.u8()? {
            TAG_INT => Value::Int(r.u64()? as i64),
            TAG_FLOAT => Value::Float(f64::from_bits(r.u64()?)),
            TAG_STR => {
                let sl = r.u32()? as usize;
                Value::Str(r.text(sl)?)
            }
            t => return Err(bad(format!("corrupt header (type tag {t} of {name})"))),
        };
        params.push((name, v));
    }
    let nr = r.u32()? as usize;
    let mut run = Vec::with_capacity(nr.min(256));
    for _ in 0..nr {
        let nl = r.u16()? as usize;
        let name = r.text(nl)?;
        run.push((name, r.u64()?));
    }
    if r.pos != start + len {
        return Err(bad("corrupt header (length mismatch)"));
    }
    Ok((
        Header {
            version,
            params,
            run,
        },
        r.pos,
    ))
}

impl Header {
    /// The stored value of a parameter.
    pub fn param(&self, name: &str) -> Option<&Value> {
        self.params.iter().find(|(k, _)| k == name).map(|(_, v)| v)
    }

    /// A run field; missing is an error naming it.
    pub fn run_field(&self, name: &str) -> Result<u64> {
        self.run
            .iter()
            .find(|(k, _)| k == name)
            .map(|&(_, v)| v)
            .ok_or_else(|| bad(format!("corrupt header (no run field {name})")))
    }

    /// The parameters the checkpoint was written with.
    pub fn to_params(&self) -> Result<Params> {
        Params::from_values(&|name| self.param(name).cloned())
            .map_err(|e| bad(format!("corrupt header ({e})")))
    }

    /// Ok when the checkpoint was written with exactly `current` (bit for bit); otherwise the
    /// error names the first parameter that differs and both values.
    pub fn check_params(&self, current: &Params) -> Result<()> {
        let fields = current.fields();
        for (name, v) in &fields {
            match self.param(name) {
                None => {
                    return Err(bad(format!(
                        "written with different parameters: {name} is not in the checkpoint \
                         ({} here)",
                        v.py()
                    )))
                }
                Some(stored) if !stored.same(v) => {
                    return Err(bad(format!(
                        "written with different parameters: {name} = {} in the checkpoint, {} here",
                        stored.py(),
                        v.py()
                    )))
                }
                Some(_) => {}
            }
        }
        if let Some((extra, _)) = self
            .params
            .iter()
            .find(|(k, _)| !fields.iter().any(|(n, _)| n == k))
        {
            return Err(bad(format!(
                "written with different parameters: {extra} is not a parameter of this build"
            )));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run() -> Vec<(&'static str, u64)> {
        vec![
            ("n", 3),
            ("box_w", 32),
            ("box_h", 32),
            ("step", 7),
            ("relax_steps", 11),
        ]
    }

    #[test]
    fn round_trip() {
        let mut p = Params::table_s1(64);
        p.integrator = crate::Integrator::Etdrk2;
        p.mu_area = 0.1 + 0.2; // not a short decimal: stored bit for bit
        let mut bytes = encode_header(&p, &run());
        bytes.extend_from_slice(b"state");
        let (h, used) = decode_header(&bytes).unwrap();
        assert_eq!(&bytes[used..], b"state");
        assert_eq!(h.version, FORMAT_VERSION);
        assert_eq!(h.to_params().unwrap(), p);
        h.check_params(&p).unwrap();
        assert_eq!(h.run_field("step").unwrap(), 7);
        assert_eq!(h.run_field("relax_steps").unwrap(), 11);
        assert!(h.run_field("nope").is_err());
        assert_eq!(h.param("integrator"), Some(&Value::Str("etdrk2".into())));
        assert_eq!(&bytes[..8], b"RDCK0002");
    }

    #[test]
    fn old_format_is_refused_naming_both_versions() {
        // what sim.rs wrote before the header existed: magic, length, Debug text, ...
        let p = Params::table_s1(64);
        let fp = format!("{p:?}");
        let mut old = b"RDCK0001".to_vec();
        old.extend_from_slice(&(fp.len() as u64).to_le_bytes());
        old.extend_from_slice(fp.as_bytes());
        old.extend_from_slice(&[0u8; 64]);
        let e = decode_header(&old).unwrap_err().to_string();
        assert!(
            e.contains("format version 1") && e.contains("reads version 2"),
            "{e}"
        );
        assert!(e.contains("older") && !e.contains('\n'), "{e}");
    }

    #[test]
    fn future_format_and_garbage_are_refused() {
        let mut b = encode_header(&Params::table_s1(64), &run());
        b[4..8].copy_from_slice(b"0003");
        let e = decode_header(&b).unwrap_err().to_string();
        assert!(e.contains("format version 3") && e.contains("newer"), "{e}");
        assert!(e.contains("reads version 2"), "{e}");
        let e = decode_header(b"garbage!").unwrap_err().to_string();
        assert!(e.contains("bad magic"), "{e}");
        let e = decode_header(b"RDCKabcd").unwrap_err().to_string();
        assert!(e.contains("bad magic"), "{e}");
        let e = decode_header(b"RDCK").unwrap_err().to_string();
        assert!(e.contains("truncated"), "{e}");
        let full = encode_header(&Params::table_s1(64), &run());
        for cut in [9, 16, 40, full.len() - 1] {
            let e = decode_header(&full[..cut]).unwrap_err().to_string();
            assert!(e.contains("truncated"), "{cut}: {e}");
        }
    }

    #[test]
    fn different_parameters_name_the_key() {
        let a = Params::table_s1(64);
        let (h, _) = decode_header(&encode_header(&a, &run())).unwrap();
        let mut b = a.clone();
        b.pe = 3.0;
        let e = h.check_params(&b).unwrap_err().to_string();
        assert!(
            e.contains("different parameters: Pe = 2.0 in the checkpoint, 3.0 here"),
            "{e}"
        );
        let mut c = a.clone();
        c.integrator = crate::Integrator::Etd1;
        let e = h.check_params(&c).unwrap_err().to_string();
        assert!(
            e.contains("integrator = 'euler' in the checkpoint, 'etd1' here"),
            "{e}"
        );
        let mut d = a.clone();
        d.l_sub = 34;
        let e = h.check_params(&d).unwrap_err().to_string();
        assert!(e.contains("L_sub = 32 in the checkpoint, 34 here"), "{e}");
    }
}

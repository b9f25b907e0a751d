//! Each site's static key pair (Curve25519, for the Noise handshake of
//! the `noise` module): the private key in a file of its own, mode 0600, never
//! leaving the site; the public key beside it (`FILE.pub`, base64), given to
//! the other site (`--peer-key`). Nothing secret is copied between sites.
//!
//! The private key file is opened once, without following a symbolic link,
//! and checked on that open descriptor (a regular file, owned by this user,
//! no access for group or others, exactly [`PRIVATE_FILE_LEN`] bytes), so no
//! rename between check and read can substitute another file. Private key
//! bytes live in [`zeroize::Zeroizing`] buffers, wiped when dropped: a key
//! left in freed memory could be read by a later allocation's owner or end
//! up in a core dump, and the compiler may drop a plain overwrite of memory
//! it sees no later read of; `zeroize` writes with volatile stores.

use std::fmt;
use std::fs;
use std::io::{self, Read, Write};
use std::path::{Path, PathBuf};
use zeroize::Zeroizing;

/// Bytes of a Curve25519 key, private or public.
pub const KEY_LEN: usize = 32;
/// First line of a private key file, before the key's base64.
const PRIVATE_TAG: &str = "mmt-private-key ";
/// Bytes of a private key file: tag, 44 base64 characters, newline.
pub const PRIVATE_FILE_LEN: usize = PRIVATE_TAG.len() + B64_LEN + 1;
/// Base64 characters of a 32-byte key (with one `=`).
const B64_LEN: usize = 44;

/// A site's private key, wiped when dropped. `Debug` never prints it.
pub struct PrivateKey(pub Zeroizing<[u8; KEY_LEN]>);

impl fmt::Debug for PrivateKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "PrivateKey(..)")
    }
}

impl From<[u8; KEY_LEN]> for PrivateKey {
    fn from(bytes: [u8; KEY_LEN]) -> Self {
        PrivateKey(Zeroizing::new(bytes))
    }
}

impl PrivateKey {
    /// A fresh random key from the OS source.
    pub fn generate() -> Result<Self, KeyError> {
        Ok(PrivateKey(Zeroizing::new(generate_private()?)))
    }
}

/// A site's public key.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PublicKey(pub [u8; KEY_LEN]);

impl fmt::Display for PublicKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&b64_encode(&self.0))
    }
}

/// This site's key pair and the one peer it accepts.
#[derive(Debug)]
pub struct SiteKeys {
    pub local: PrivateKey,
    pub local_public: PublicKey,
    pub peer: PublicKey,
}

impl SiteKeys {
    /// `local`'s pair with `peer` as the only peer accepted.
    pub fn new(local: PrivateKey, peer: PublicKey) -> Result<Self, KeyError> {
        let local_public = public_of(&local)?;
        Ok(SiteKeys {
            local,
            local_public,
            peer,
        })
    }
}

/// Fresh keys for two sites that accept each other, master site's first
/// (in-memory links: tests, simulations, benchmarks).
pub fn site_pair() -> Result<(SiteKeys, SiteKeys), KeyError> {
    let (m, s) = (PrivateKey::generate()?, PrivateKey::generate()?);
    let (m_pub, s_pub) = (public_of(&m)?, public_of(&s)?);
    Ok((SiteKeys::new(m, s_pub)?, SiteKeys::new(s, m_pub)?))
}

/// Why a key could not be written or used.
#[derive(Debug)]
pub enum KeyError {
    /// Reading or writing the file failed.
    Io { path: PathBuf, err: io::Error },
    /// `keygen` refuses to replace an existing key.
    Exists(PathBuf),
    /// Group or other may read or write the file.
    Permissions { path: PathBuf, mode: u32 },
    /// Not a regular file, or owned by another user.
    NotOwnFile { path: PathBuf, why: &'static str },
    /// A pre-shared key file of an earlier release.
    PreShared(PathBuf),
    /// Neither a private key file nor a public key.
    Format { what: String, why: &'static str },
    /// Key generation failed.
    Random(String),
}

impl fmt::Display for KeyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            KeyError::Io { path, err } => write!(f, "key file {}: {err}", path.display()),
            KeyError::Exists(p) => write!(
                f,
                "key file {} exists; refusing to overwrite it (remove it first if you mean to \
                 replace this site's key, then give the other site the new FILE.pub)",
                p.display()
            ),
            KeyError::Permissions { path, mode } => write!(
                f,
                "key file {} has mode {mode:04o}: group or others may read or write it; \
                 run `chmod 600 {}`",
                path.display(),
                path.display()
            ),
            KeyError::NotOwnFile { path, why } => write!(f, "key file {}: {why}", path.display()),
            KeyError::PreShared(p) => write!(
                f,
                "key file {} is a pre-shared link key of an earlier mmt-host; the link now \
                 uses a key pair per site: run `mmt-host keygen site.key` on each site, start \
                 each with `--key site.key --peer-key OTHER.pub` (the other site's site.key.pub \
                 or the base64 it printed), and delete the old shared file on both sites",
                p.display()
            ),
            KeyError::Format { what, why } => write!(f, "{what}: {why}"),
            KeyError::Random(e) => write!(f, "key generation failed: {e}"),
        }
    }
}

impl std::error::Error for KeyError {}

/// Fill `buf` from the OS random source.
pub fn os_random(buf: &mut [u8]) -> Result<(), KeyError> {
    getrandom::getrandom(buf).map_err(|e| KeyError::Random(e.to_string()))
}

/// The public key of `private` (X25519 base point multiplication).
pub fn public_of(private: &PrivateKey) -> Result<PublicKey, KeyError> {
    public_key(&private.0).map(PublicKey)
}

/// `FILE.pub` beside `FILE`.
pub fn public_path(private: &Path) -> PathBuf {
    let mut p = private.as_os_str().to_owned();
    p.push(".pub");
    PathBuf::from(p)
}

fn create_new(path: &Path, mode: u32) -> Result<fs::File, KeyError> {
    let mut opts = fs::OpenOptions::new();
    opts.write(true).create_new(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        opts.mode(mode);
    }
    #[cfg(not(unix))]
    let _ = mode;
    opts.open(path).map_err(|err| {
        if err.kind() == io::ErrorKind::AlreadyExists {
            KeyError::Exists(path.to_path_buf())
        } else {
            KeyError::Io {
                path: path.to_path_buf(),
                err,
            }
        }
    })
}

fn write_file(path: &Path, mode: u32, bytes: &[u8]) -> Result<(), KeyError> {
    let mut file = create_new(path, mode)?;
    let io_err = |err| KeyError::Io {
        path: path.to_path_buf(),
        err,
    };
    file.write_all(bytes).map_err(io_err)?;
    file.sync_all().map_err(io_err)
}

/// Write a fresh private key to `path` (mode 0600) and its public key to
/// `path.pub`; never replaces a file. Returns the public key.
pub fn keygen(path: &Path) -> Result<PublicKey, KeyError> {
    let private = PrivateKey::generate()?;
    let public = public_of(&private)?;
    let pub_path = public_path(path);
    if pub_path.exists() {
        return Err(KeyError::Exists(pub_path));
    }
    let mut text = Zeroizing::new(String::with_capacity(PRIVATE_FILE_LEN));
    text.push_str(PRIVATE_TAG);
    text.push_str(&Zeroizing::new(b64_encode(&private.0[..])));
    text.push('\n');
    write_file(path, 0o600, text.as_bytes())?;
    write_file(&pub_path, 0o644, format!("{public}\n").as_bytes())?;
    Ok(public)
}

/// Open `path` once, without following a symbolic link.
fn open_no_follow(path: &Path) -> io::Result<fs::File> {
    let mut opts = fs::OpenOptions::new();
    opts.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        opts.custom_flags(libc::O_NOFOLLOW);
    }
    opts.open(path)
}

/// Type, owner and mode of the open file, then its length.
fn check_open_file(path: &Path, file: &fs::File) -> Result<u64, KeyError> {
    let meta = file.metadata().map_err(|err| KeyError::Io {
        path: path.to_path_buf(),
        err,
    })?;
    let refuse = |why| KeyError::NotOwnFile {
        path: path.to_path_buf(),
        why,
    };
    if !meta.is_file() {
        return Err(refuse("not a regular file"));
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        // SAFETY: geteuid has no preconditions and cannot fail.
        if meta.uid() != unsafe { libc::geteuid() } {
            return Err(refuse(
                "owned by another user; only its owner may hold a site key",
            ));
        }
        let mode = meta.mode() & 0o7777;
        if mode & 0o077 != 0 {
            return Err(KeyError::Permissions {
                path: path.to_path_buf(),
                mode,
            });
        }
    }
    Ok(meta.len())
}

/// Read this site's private key from `path`: refuses a link, another
/// user's file, one group or others may access, a pre-shared key file and
/// any other content.
pub fn load_private(path: &Path) -> Result<PrivateKey, KeyError> {
    let io_err = |err| KeyError::Io {
        path: path.to_path_buf(),
        err,
    };
    let mut file = open_no_follow(path).map_err(|err| {
        if err.raw_os_error() == Some(libc_eloop()) {
            KeyError::NotOwnFile {
                path: path.to_path_buf(),
                why: "a symbolic link; give the key file itself",
            }
        } else {
            io_err(err)
        }
    })?;
    let len = check_open_file(path, &file)?;
    if len == KEY_LEN as u64 {
        return Err(KeyError::PreShared(path.to_path_buf()));
    }
    let bad = || KeyError::Format {
        what: format!("key file {}", path.display()),
        why: "not a private key of `mmt-host keygen`",
    };
    if len != PRIVATE_FILE_LEN as u64 {
        return Err(bad());
    }
    let mut buf = Zeroizing::new([0u8; PRIVATE_FILE_LEN]);
    file.read_exact(&mut buf[..]).map_err(io_err)?;
    let mut extra = [0u8; 1];
    if file.read(&mut extra).map_err(io_err)? != 0 {
        return Err(bad());
    }
    let text = buf
        .strip_prefix(PRIVATE_TAG.as_bytes())
        .and_then(|t| t.strip_suffix(b"\n"))
        .ok_or_else(bad)?;
    let key = b64_decode_key(text).ok_or_else(bad)?;
    Ok(PrivateKey(key))
}

#[cfg(unix)]
fn libc_eloop() -> i32 {
    libc::ELOOP
}

#[cfg(not(unix))]
fn libc_eloop() -> i32 {
    -1
}

/// The peer's public key: the base64 text itself, or a file holding it.
pub fn load_peer(arg: &str) -> Result<PublicKey, KeyError> {
    if let Some(k) = b64_decode_key(arg.trim().as_bytes()) {
        return Ok(PublicKey(*k));
    }
    let path = Path::new(arg);
    let text = fs::read_to_string(path).map_err(|err| KeyError::Io {
        path: path.to_path_buf(),
        err,
    })?;
    b64_decode_key(text.trim().as_bytes())
        .map(|k| PublicKey(*k))
        .ok_or_else(|| KeyError::Format {
            what: format!("--peer-key {arg}"),
            why: "neither a public key (44 base64 characters) nor a FILE.pub holding one",
        })
}

/// This site's keys: `--key FILE` and `--peer-key FILE.pub|BASE64`.
pub fn load(private: &Path, peer: &str) -> Result<SiteKeys, KeyError> {
    SiteKeys::new(load_private(private)?, load_peer(peer)?)
}

const B64: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

/// Standard base64 with padding (RFC 4648 section 4).
pub fn b64_encode(bytes: &[u8]) -> String {
    let mut s = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for c in bytes.chunks(3) {
        let n = (c[0] as u32) << 16
            | (*c.get(1).unwrap_or(&0) as u32) << 8
            | *c.get(2).unwrap_or(&0) as u32;
        for i in 0..4 {
            if i <= c.len() {
                s.push(B64[(n >> (18 - 6 * i) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

/// Decode the base64 of a 32-byte key (44 characters, one `=`).
pub fn b64_decode_key(text: &[u8]) -> Option<Zeroizing<[u8; KEY_LEN]>> {
    if text.len() != B64_LEN || text[B64_LEN - 1] != b'=' || text[..B64_LEN - 1].contains(&b'=') {
        return None;
    }
    let mut out = Zeroizing::new([0u8; KEY_LEN + 1]);
    for (i, quad) in text.chunks(4).enumerate() {
        let mut n = 0u32;
        for &ch in quad {
            let v = match ch {
                b'=' => 0,
                _ => B64.iter().position(|&b| b == ch)? as u32,
            };
            n = n << 6 | v;
        }
        let o = &mut out[3 * i..3 * i + 3];
        o.copy_from_slice(&n.to_be_bytes()[1..]);
    }
    if out[KEY_LEN] != 0 {
        return None;
    }
    let mut key = Zeroizing::new([0u8; KEY_LEN]);
    key.copy_from_slice(&out[..KEY_LEN]);
    Some(key)
}

/// A fresh private key (a random Curve25519 scalar, clamped on use).
pub fn generate_private() -> Result<[u8; KEY_LEN], KeyError> {
    let mut k = [0u8; KEY_LEN];
    os_random(&mut k)?;
    Ok(k)
}

/// The public key of a private one (X25519 of the base point, RFC 7748).
pub fn public_key(private: &[u8; KEY_LEN]) -> Result<[u8; KEY_LEN], KeyError> {
    let scalar = Zeroizing::new(*private);
    Ok(curve25519_dalek::MontgomeryPoint::mul_base_clamped(*scalar).to_bytes())
}

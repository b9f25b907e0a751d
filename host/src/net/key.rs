//! The pre-shared key file: 32 random bytes, mode 0600, refused if group
//! or others may read it. Both sites hold the same file; copy it over a channel you
//! trust (scp, a USB stick), never over the link it protects.

use std::fmt;
use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// Bytes of the pre-shared key.
pub const KEY_LEN: usize = 32;

/// The pre-shared key. `Debug` never prints the bytes.
#[derive(Clone, PartialEq, Eq)]
pub struct Psk(pub [u8; KEY_LEN]);

impl fmt::Debug for Psk {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Psk(..)")
    }
}

/// Why a key file could not be written or used.
#[derive(Debug)]
pub enum KeyError {
    /// Reading or writing the file failed.
    Io { path: PathBuf, err: io::Error },
    /// `keygen` refuses to replace an existing key.
    Exists(PathBuf),
    /// Group or other may read or write the file.
    Permissions { path: PathBuf, mode: u32 },
    /// The file does not hold exactly [`KEY_LEN`] bytes.
    Length { path: PathBuf, len: u64 },
    /// The OS random source failed.
    Random(String),
}

impl fmt::Display for KeyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            KeyError::Io { path, err } => write!(f, "key file {}: {err}", path.display()),
            KeyError::Exists(p) => write!(
                f,
                "key file {} exists; refusing to overwrite it (remove it first if you mean to \
                 replace the key on both sites)",
                p.display()
            ),
            KeyError::Permissions { path, mode } => write!(
                f,
                "key file {} has mode {mode:04o}: group or others may read or write it; \
                 run `chmod 600 {}`",
                path.display(),
                path.display()
            ),
            KeyError::Length { path, len } => write!(
                f,
                "key file {} holds {len} bytes, a key is exactly {KEY_LEN} (make one with \
                 `mmt-host keygen FILE`)",
                path.display()
            ),
            KeyError::Random(e) => write!(f, "OS random source failed: {e}"),
        }
    }
}

impl std::error::Error for KeyError {}

/// Fill `buf` from the OS random source.
pub fn os_random(buf: &mut [u8]) -> Result<(), KeyError> {
    getrandom::getrandom(buf).map_err(|e| KeyError::Random(e.to_string()))
}

/// Write a fresh key to `path` with mode 0600; never replaces a file.
pub fn keygen(path: &Path) -> Result<Psk, KeyError> {
    let mut key = [0u8; KEY_LEN];
    os_random(&mut key)?;
    let io_err = |err| KeyError::Io {
        path: path.to_path_buf(),
        err,
    };
    let mut opts = fs::OpenOptions::new();
    opts.write(true).create_new(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        opts.mode(0o600);
    }
    let mut file = opts.open(path).map_err(|err| {
        if err.kind() == io::ErrorKind::AlreadyExists {
            KeyError::Exists(path.to_path_buf())
        } else {
            io_err(err)
        }
    })?;
    file.write_all(&key).map_err(io_err)?;
    file.sync_all().map_err(io_err)?;
    Ok(Psk(key))
}

/// Read the key at `path`: refuses a file group or others may access and
/// one of the wrong length.
pub fn load(path: &Path) -> Result<Psk, KeyError> {
    let io_err = |err| KeyError::Io {
        path: path.to_path_buf(),
        err,
    };
    let meta = fs::metadata(path).map_err(io_err)?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = meta.permissions().mode() & 0o7777;
        if mode & 0o077 != 0 {
            return Err(KeyError::Permissions {
                path: path.to_path_buf(),
                mode,
            });
        }
    }
    if meta.len() != KEY_LEN as u64 {
        return Err(KeyError::Length {
            path: path.to_path_buf(),
            len: meta.len(),
        });
    }
    let bytes = fs::read(path).map_err(io_err)?;
    let key: [u8; KEY_LEN] = bytes.as_slice().try_into().map_err(|_| KeyError::Length {
        path: path.to_path_buf(),
        len: bytes.len() as u64,
    })?;
    Ok(Psk(key))
}

//! Receiving many datagrams in one system call (`recvmmsg(2)` on Linux):
//! under a flood the cost of a datagram is mostly the call that reads it,
//! so reading a batch per call lets one tick drain far more of a flood in
//! the same time, and the honest datagrams behind it are not dropped by a
//! full socket buffer. Elsewhere, one `recv_from` per datagram.

use protocol::datagram::MAX_DATAGRAM;
use std::io;
use std::net::{SocketAddr, UdpSocket};

/// Bytes of each receive buffer: one more than any datagram of the link,
/// so a longer one shows up as too long instead of being cut to a valid
/// size.
pub const BUF_LEN: usize = MAX_DATAGRAM + 1;
/// Datagrams one call reads at most.
pub const BATCH: usize = 32;

/// The receive buffers of one batch, made once.
pub type Buffers = [[u8; BUF_LEN]; BATCH];

/// Read up to `bufs.len()` waiting datagrams without blocking into `bufs`,
/// their lengths and sources into `got`; returns how many (0: none).
#[cfg(target_os = "linux")]
pub fn recv_batch(
    socket: &UdpSocket,
    bufs: &mut Buffers,
    got: &mut [(usize, Option<SocketAddr>); BATCH],
) -> io::Result<usize> {
    use std::os::fd::AsRawFd;
    let n = BATCH;
    // SAFETY: zeroed `sockaddr_storage`, `iovec` and `mmsghdr` are valid
    // (plain C structs); each header points at its own buffer and address
    // slot, all of which outlive the call, and `vlen` is their count.
    unsafe {
        let mut addrs: [libc::sockaddr_storage; BATCH] = std::mem::zeroed();
        let mut iovs: [libc::iovec; BATCH] = std::mem::zeroed();
        let mut msgs: [libc::mmsghdr; BATCH] = std::mem::zeroed();
        for i in 0..n {
            iovs[i] = libc::iovec {
                iov_base: bufs[i].as_mut_ptr().cast(),
                iov_len: BUF_LEN,
            };
            msgs[i].msg_hdr.msg_name = (&mut addrs[i] as *mut libc::sockaddr_storage).cast();
            msgs[i].msg_hdr.msg_namelen = std::mem::size_of::<libc::sockaddr_storage>() as u32;
            msgs[i].msg_hdr.msg_iov = &mut iovs[i];
            msgs[i].msg_hdr.msg_iovlen = 1;
        }
        let r = libc::recvmmsg(
            socket.as_raw_fd(),
            msgs.as_mut_ptr(),
            n as libc::c_uint,
            libc::MSG_DONTWAIT,
            std::ptr::null_mut(),
        );
        if r < 0 {
            let e = io::Error::last_os_error();
            return if e.kind() == io::ErrorKind::WouldBlock {
                Ok(0)
            } else {
                Err(e)
            };
        }
        let r = r as usize;
        for i in 0..r {
            got[i] = (msgs[i].msg_len as usize, address(&addrs[i]));
        }
        Ok(r)
    }
}

/// The socket address in `a`, if IPv4 or IPv6.
#[cfg(target_os = "linux")]
fn address(a: &libc::sockaddr_storage) -> Option<SocketAddr> {
    use std::net::{Ipv4Addr, Ipv6Addr, SocketAddrV4, SocketAddrV6};
    match a.ss_family as libc::c_int {
        libc::AF_INET => {
            // SAFETY: the family says the storage holds a sockaddr_in.
            let v4 = unsafe { &*(a as *const libc::sockaddr_storage).cast::<libc::sockaddr_in>() };
            let ip = Ipv4Addr::from(u32::from_be(v4.sin_addr.s_addr));
            Some(SocketAddr::V4(SocketAddrV4::new(
                ip,
                u16::from_be(v4.sin_port),
            )))
        }
        libc::AF_INET6 => {
            // SAFETY: the family says the storage holds a sockaddr_in6.
            let v6 = unsafe { &*(a as *const libc::sockaddr_storage).cast::<libc::sockaddr_in6>() };
            let ip = Ipv6Addr::from(v6.sin6_addr.s6_addr);
            Some(SocketAddr::V6(SocketAddrV6::new(
                ip,
                u16::from_be(v6.sin6_port),
                v6.sin6_flowinfo,
                v6.sin6_scope_id,
            )))
        }
        _ => None,
    }
}

/// One `recv_from` per datagram where `recvmmsg` is not available.
#[cfg(not(target_os = "linux"))]
pub fn recv_batch(
    socket: &UdpSocket,
    bufs: &mut Buffers,
    got: &mut [(usize, Option<SocketAddr>); BATCH],
) -> io::Result<usize> {
    let mut k = 0;
    while k < BATCH {
        match socket.recv_from(&mut bufs[k]) {
            Ok((n, from)) => got[k] = (n, Some(from)),
            Err(e) if e.kind() == io::ErrorKind::WouldBlock => break,
            Err(e) => return Err(e),
        }
        k += 1;
    }
    Ok(k)
}

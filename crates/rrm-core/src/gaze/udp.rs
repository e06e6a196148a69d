//! A UDP gaze receiver on a background thread.
//!
//! The thread owns the socket and does nothing but read, parse and publish, so a flood costs
//! one datagram's work per datagram and no memory: only the newest sample is kept. It stops
//! when the source is dropped: the stop flag is set and an empty datagram wakes the blocked
//! read at once; a 50 ms read timeout bounds the wait if that wake-up is lost.

use super::feed::{Checks, Config, Feed};
use super::{clock_ns, native, smi, Source};
use crate::error::{invalid, Result};
use std::net::{IpAddr, Ipv4Addr, Ipv6Addr, SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

/// The wire format a UDP source expects.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// The 32-byte binary datagram of `native.rs`.
    Native,
    /// SMI iView X `ET_SPL` text lines (`smi.rs`).
    Smi,
}

impl Format {
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "native" => Ok(Format::Native),
            "smi" => Ok(Format::Smi),
            _ => Err(invalid(format!(
                "unknown gaze format '{s}'; use 'native' or 'smi'"
            ))),
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Format::Native => "native",
            Format::Smi => "smi",
        }
    }
}

/// Largest UDP payload; reading into a buffer this size never cuts a datagram short, so an
/// oversized one is seen whole and counted as such.
const BUF: usize = 65_536;
const READ_TIMEOUT: Duration = Duration::from_millis(50);
/// The receive buffer asked of the kernel (it grants at most net.core.rmem_max, and doubles
/// that for its bookkeeping). The default, 208 KiB, holds about 5 ms of a 50,000 datagram/s
/// flood (each small datagram costs the buffer about 1 KiB): the soak run lost 8% of every
/// datagram, real samples among them, whenever a busy machine kept the receiver off the CPU
/// for a few milliseconds. 4 MiB holds about 100 ms of it; it costs memory only while full.
pub const RECV_BUFFER_BYTES: usize = 4 << 20;

pub struct UdpSource {
    feed: Arc<Feed>,
    format: Format,
    local: SocketAddr,
    socket: Arc<UdpSocket>,
    tracker: Option<SocketAddr>,
    stop: Arc<AtomicBool>,
    socket_errors: Arc<AtomicU64>,
    thread: Option<JoinHandle<()>>,
}

impl UdpSource {
    /// Binds `bind` (port 0 picks a free one) and starts receiving. For SMI, `tracker` is the
    /// iView X command address: `ET_STR` is sent there now and `ET_EST` on close.
    pub fn start(
        bind: SocketAddr,
        format: Format,
        tracker: Option<SocketAddr>,
        config: Config,
    ) -> Result<Self> {
        if tracker.is_some() && format != Format::Smi {
            return Err(invalid(
                "a tracker address is for the 'smi' format (the iView X command address)",
            ));
        }
        let feed = Arc::new(Feed::new(config, Checks { clock: true })?);
        let socket =
            UdpSocket::bind(bind).map_err(|e| invalid(format!("cannot bind UDP {bind}: {e}")))?;
        socket
            .set_read_timeout(Some(READ_TIMEOUT))
            .map_err(|e| invalid(format!("cannot set a read timeout on UDP {bind}: {e}")))?;
        // Best effort: a smaller buffer than asked is still a working source.
        let _ = set_recv_buffer(&socket, RECV_BUFFER_BYTES);
        let local = socket
            .local_addr()
            .map_err(|e| invalid(format!("cannot read the bound address: {e}")))?;
        let socket = Arc::new(socket);
        let stop = Arc::new(AtomicBool::new(false));
        let socket_errors = Arc::new(AtomicU64::new(0));
        let thread = {
            let (feed, socket, stop, errors) = (
                feed.clone(),
                socket.clone(),
                stop.clone(),
                socket_errors.clone(),
            );
            std::thread::Builder::new()
                .name(format!("rrm-gaze-udp-{}", local.port()))
                .spawn(move || receive(&socket, format, &feed, &stop, &errors))
                .map_err(|e| invalid(format!("cannot start the gaze receiver thread: {e}")))?
        };
        let src = UdpSource {
            feed,
            format,
            local,
            socket,
            tracker,
            stop,
            socket_errors,
            thread: Some(thread),
        };
        if format == Format::Smi {
            if let Some(t) = tracker {
                src.socket.send_to(smi::START, t).map_err(|e| {
                    invalid(format!("cannot send ET_STR to the tracker at {t}: {e}"))
                })?;
            }
        }
        Ok(src)
    }

    pub fn local_addr(&self) -> SocketAddr {
        self.local
    }

    pub fn format(&self) -> Format {
        self.format
    }

    /// Read errors other than timeouts (the thread carries on after each).
    pub fn socket_errors(&self) -> u64 {
        self.socket_errors.load(Ordering::Relaxed)
    }

    pub fn is_running(&self) -> bool {
        self.thread.as_ref().is_some_and(|t| !t.is_finished())
    }

    /// Stops the receiver (sending `ET_EST` to an SMI tracker first) and joins it. Idempotent.
    pub fn close(&mut self) {
        let Some(thread) = self.thread.take() else {
            return;
        };
        if self.format == Format::Smi {
            if let Some(t) = self.tracker {
                // Best effort: the tracker may be gone already.
                let _ = self.socket.send_to(smi::STOP, t);
            }
        }
        self.stop.store(true, Ordering::SeqCst);
        let wake_ip: IpAddr = match self.local.ip() {
            ip if !ip.is_unspecified() => ip,
            IpAddr::V4(_) => Ipv4Addr::LOCALHOST.into(),
            IpAddr::V6(_) => Ipv6Addr::LOCALHOST.into(),
        };
        let _ = self
            .socket
            .send_to(&[], SocketAddr::new(wake_ip, self.local.port()));
        let _ = thread.join();
    }
}

impl Source for UdpSource {
    fn feed(&self) -> &Arc<Feed> {
        &self.feed
    }
    fn running(&self) -> bool {
        self.is_running()
    }
    fn close(&mut self) {
        UdpSource::close(self);
    }
    fn counters(&self) -> Vec<(&'static str, u64)> {
        vec![("socket_errors", self.socket_errors())]
    }
}

/// An IP address (or "localhost") and port. Host names are not looked up, so a bad one fails
/// at once instead of waiting on DNS.
pub fn socket_addr(host: &str, port: u16) -> Result<SocketAddr> {
    let ip: IpAddr = match host {
        "localhost" => Ipv4Addr::LOCALHOST.into(),
        h => h.parse().map_err(|_| {
            invalid(format!(
                "host must be an IP address such as 127.0.0.1, 0.0.0.0 or ::1, got '{h}'"
            ))
        })?,
    };
    Ok(SocketAddr::new(ip, port))
}

impl Drop for UdpSource {
    fn drop(&mut self) {
        self.close();
    }
}

/// SO_RCVBUF; the kernel caps it at net.core.rmem_max.
#[cfg(unix)]
fn set_recv_buffer(socket: &UdpSocket, bytes: usize) -> std::io::Result<()> {
    use std::os::fd::AsRawFd;
    let v = libc::c_int::try_from(bytes).unwrap_or(libc::c_int::MAX);
    // SAFETY: setsockopt reads `size_of::<c_int>()` bytes from a live c_int on an open socket.
    let r = unsafe {
        libc::setsockopt(
            socket.as_raw_fd(),
            libc::SOL_SOCKET,
            libc::SO_RCVBUF,
            (&v as *const libc::c_int).cast(),
            std::mem::size_of::<libc::c_int>() as libc::socklen_t,
        )
    };
    if r == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

#[cfg(not(unix))]
fn set_recv_buffer(_socket: &UdpSocket, _bytes: usize) -> std::io::Result<()> {
    Ok(())
}

fn receive(socket: &UdpSocket, format: Format, feed: &Feed, stop: &AtomicBool, errors: &AtomicU64) {
    let mut buf = vec![0u8; BUF];
    while !stop.load(Ordering::Relaxed) {
        match socket.recv_from(&mut buf) {
            Ok((n, peer)) => {
                if stop.load(Ordering::Relaxed) {
                    break;
                }
                let arrival = clock_ns();
                let d = &buf[..n];
                match format {
                    Format::Native => {
                        feed.ingest_from(native::parse(d), arrival, || {
                            format!("{n}-byte datagram from {peer}")
                        });
                    }
                    Format::Smi => smi::parse_datagram(d, |p| {
                        feed.ingest_from(p, arrival, || {
                            format!("line in a {n}-byte datagram from {peer}")
                        });
                    }),
                }
            }
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) => {}
            Err(_) => {
                // E.g. ECONNREFUSED after an ICMP error for ET_STR: count it, back off briefly so a
                // persistent error cannot spin the core, and keep receiving.
                errors.fetch_add(1, Ordering::Relaxed);
                std::thread::sleep(Duration::from_millis(1));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Instant;

    fn wait_for(what: &str, mut f: impl FnMut() -> bool) {
        let deadline = Instant::now() + Duration::from_secs(10);
        while !f() {
            assert!(Instant::now() < deadline, "timed out waiting for {what}");
            std::thread::yield_now();
        }
    }

    /// SO_RCVBUF as the kernel granted it (twice what it accepted of the request).
    #[cfg(target_os = "linux")]
    fn granted_buffer(s: &UdpSocket) -> usize {
        use std::os::fd::AsRawFd;
        let mut v: libc::c_int = 0;
        let mut len = std::mem::size_of::<libc::c_int>() as libc::socklen_t;
        // SAFETY: getsockopt writes at most `len` bytes into the live c_int.
        let r = unsafe {
            libc::getsockopt(
                s.as_raw_fd(),
                libc::SOL_SOCKET,
                libc::SO_RCVBUF,
                (&mut v as *mut libc::c_int).cast(),
                &mut len,
            )
        };
        assert_eq!(r, 0);
        v as usize
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn the_receive_buffer_is_as_large_as_the_kernel_allows() {
        let src = UdpSource::start(
            "127.0.0.1:0".parse().unwrap(),
            Format::Native,
            None,
            Config::default(),
        )
        .unwrap();
        let max: usize = std::fs::read_to_string("/proc/sys/net/core/rmem_max")
            .expect("Linux has net.core.rmem_max")
            .trim()
            .parse()
            .unwrap();
        // The kernel doubles what it grants; the default is 212,992 bytes, granted 425,984.
        assert_eq!(granted_buffer(&src.socket), 2 * RECV_BUFFER_BYTES.min(max));
    }

    #[test]
    fn receives_and_closes_promptly() {
        let mut src = UdpSource::start(
            "127.0.0.1:0".parse().unwrap(),
            Format::Native,
            None,
            Config::default(),
        )
        .unwrap();
        let tx = UdpSocket::bind("127.0.0.1:0").unwrap();
        tx.send_to(
            &native::encode(1, 10, 100.0, 200.0, true, false),
            src.local_addr(),
        )
        .unwrap();
        wait_for("a sample", || src.latest().is_some());
        let s = src.latest().unwrap();
        assert_eq!((s.raw_x, s.raw_y, s.seq), (100.0, 200.0, Some(1)));
        let t = Instant::now();
        src.close();
        assert!(!src.is_running());
        // Woken by the empty datagram, not the 50 ms timeout (generous for a loaded machine).
        assert!(t.elapsed() < Duration::from_secs(2));
    }
}

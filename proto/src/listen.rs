//! Where a server listens: an address it binds, or a listening socket it inherits from the process that
//! started it. A supervisor that binds the socket once and hands it to each incarnation of a server keeps
//! the port across restarts, leaves no window in which another process can take it, and lets clients
//! that connect while the server restarts wait in the socket's backlog instead of being refused.

use std::fmt;
use std::net::SocketAddr;
use std::os::fd::{AsRawFd, FromRawFd, RawFd};
use std::process::Command;

/// A server's listening socket, before it is opened.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ListenOn {
    /// Bind this address (port 0: a free port of the kernel's choosing).
    Address(SocketAddr),
    /// Take over this file descriptor, a listening TCP socket the parent left open for this process.
    InheritedFd(RawFd),
}

impl fmt::Display for ListenOn {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ListenOn::Address(address) => write!(f, "{address}"),
            ListenOn::InheritedFd(fd) => write!(f, "the inherited socket on file descriptor {fd}"),
        }
    }
}

impl ListenOn {
    /// `--listen-fd` when given, else `--listen`.
    pub fn from_args(listen: SocketAddr, listen_fd: Option<RawFd>) -> ListenOn {
        listen_fd.map_or(ListenOn::Address(listen), ListenOn::InheritedFd)
    }

    /// The open listener (a tokio runtime must be running).
    pub async fn open(self) -> std::io::Result<tokio::net::TcpListener> {
        match self {
            ListenOn::Address(address) => tokio::net::TcpListener::bind(address).await,
            ListenOn::InheritedFd(fd) => {
                // Only 0, 1 and 2 are always open; a supervisor hands its socket on 3 or above.
                if fd < 3 {
                    return Err(std::io::Error::new(
                        std::io::ErrorKind::InvalidInput,
                        format!("--listen-fd {fd}: standard input, output and error are not listening sockets"),
                    ));
                }
                // SAFETY: the parent opened this descriptor for this process to own, and nothing else in
                // this process has taken it (it is not one the process opened itself).
                let listener = unsafe { std::net::TcpListener::from_raw_fd(fd) };
                if let Err(error) = listener.local_addr() {
                    // Not a socket: give the descriptor back untouched rather than close someone's file.
                    std::mem::forget(listener);
                    return Err(std::io::Error::new(
                        error.kind(),
                        format!("--listen-fd {fd} is not a TCP socket: {error}"),
                    ));
                }
                listener.set_nonblocking(true)?;
                tokio::net::TcpListener::from_std(listener)
            }
        }
    }
}

/// Arranges for `command`'s child to inherit `listener` (under the same descriptor number, which is
/// returned: give the child `--listen-fd` with it). The listener stays open here, so the port outlives
/// the child.
pub fn hand_over(command: &mut Command, listener: &std::net::TcpListener) -> RawFd {
    use std::os::unix::process::CommandExt;
    let fd = listener.as_raw_fd();
    // SAFETY: between fork and exec the closure only clears the descriptor's close-on-exec flag with
    // fcntl, which is async-signal-safe, on a descriptor the parent holds open.
    unsafe {
        command.pre_exec(move || {
            if libc::fcntl(fd, libc::F_SETFD, 0) == -1 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    fd
}

#[cfg(test)]
mod tests {
    use std::os::fd::IntoRawFd;

    use super::*;

    #[tokio::test]
    async fn an_inherited_listener_serves_the_port_it_was_bound_to() {
        let std_listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        let address = std_listener.local_addr().unwrap();
        let listener = ListenOn::InheritedFd(std_listener.into_raw_fd()).open().await.unwrap();
        assert_eq!(listener.local_addr().unwrap(), address);
        let client = tokio::spawn(tokio::net::TcpStream::connect(address));
        listener.accept().await.unwrap();
        client.await.unwrap().unwrap();
    }

    #[tokio::test]
    async fn a_descriptor_that_is_no_socket_is_refused_and_left_open() {
        let file = tempfile::tempfile().unwrap();
        let fd = file.into_raw_fd();
        let error = ListenOn::InheritedFd(fd).open().await.unwrap_err();
        assert!(error.to_string().contains("is not a TCP socket"), "{error}");
        // Still open, and still the file.
        // SAFETY: `fd` was ours, and `open` gave it back untouched.
        let file = unsafe { std::fs::File::from_raw_fd(fd) };
        assert!(file.metadata().unwrap().is_file());
        let standard = ListenOn::InheritedFd(1).open().await.unwrap_err();
        assert!(standard.to_string().contains("standard input"), "{standard}");
    }
}

//! A CAN interface as the host tools use it: send a frame, receive one with a timeout.
//! Two implementations: [`SocketLink`] (Linux SocketCAN: `vcan0`, `can0`) and
//! [`MemoryBus`] (an in-process bus of any number of nodes, for tests on machines without
//! CAN). `myogrip flash`, the simulated hand and the host-built controller talk through
//! this trait only, so their logic runs on either.
use std::sync::mpsc;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use embedded_can::{Frame, Id};
use myogrip_shared::protocol::RawFrame;

/// Why a link operation failed.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    /// The interface is down (`ENETDOWN`): nothing can be sent or received. On vcan this is
    /// the closest thing to a bus-off controller.
    #[error("CAN interface is down")]
    Down,
    #[error("CAN I/O: {0}")]
    Io(#[from] std::io::Error),
}

/// One node's access to a CAN bus. A node does not receive its own frames (SocketCAN's
/// default, `CAN_RAW_RECV_OWN_MSGS` off).
pub trait CanLink {
    fn send(&mut self, frame: &RawFrame) -> Result<(), LinkError>;
    /// The next frame, waiting at most `timeout`; `Ok(None)` if none came in time.
    fn recv(&mut self, timeout: Duration) -> Result<Option<RawFrame>, LinkError>;
}

impl<L: CanLink + ?Sized> CanLink for Box<L> {
    fn send(&mut self, frame: &RawFrame) -> Result<(), LinkError> {
        (**self).send(frame)
    }
    fn recv(&mut self, timeout: Duration) -> Result<Option<RawFrame>, LinkError> {
        (**self).recv(timeout)
    }
}

/// Opens `iface` as a SocketCAN link.
pub fn open(iface: &str) -> anyhow::Result<SocketLink> {
    SocketLink::open(iface)
}

/// A SocketCAN raw socket bound to one interface.
pub struct SocketLink {
    socket: socketcan::CanSocket,
}

impl SocketLink {
    pub fn open(iface: &str) -> anyhow::Result<SocketLink> {
        use anyhow::Context;
        use socketcan::Socket;
        let socket = socketcan::CanSocket::open(iface).with_context(|| {
            format!("opening CAN interface `{iface}` (is it up? `ip link set {iface} up`)")
        })?;
        Ok(SocketLink { socket })
    }
}

fn io_error(e: std::io::Error) -> LinkError {
    if e.raw_os_error() == Some(libc_enetdown()) {
        LinkError::Down
    } else {
        LinkError::Io(e)
    }
}

/// `ENETDOWN` on Linux.
const fn libc_enetdown() -> i32 {
    100
}

impl CanLink for SocketLink {
    fn send(&mut self, frame: &RawFrame) -> Result<(), LinkError> {
        use socketcan::Socket;
        let frame = to_socketcan(frame)?;
        self.socket.write_frame(&frame).map_err(io_error)
    }

    fn recv(&mut self, timeout: Duration) -> Result<Option<RawFrame>, LinkError> {
        use socketcan::Socket;
        loop {
            let frame = match self.socket.read_frame_timeout(timeout) {
                Ok(f) => f,
                Err(e) if matches!(e.kind(), std::io::ErrorKind::TimedOut) => return Ok(None),
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(io_error(e)),
            };
            // Error frames (none on vcan, and only with an error filter) are not data.
            if let Some(raw) = from_socketcan(&frame) {
                return Ok(Some(raw));
            }
        }
    }
}

fn to_socketcan(frame: &RawFrame) -> Result<socketcan::CanFrame, LinkError> {
    let made = if frame.is_remote_frame() {
        socketcan::CanFrame::new_remote(frame.id(), frame.dlc())
    } else {
        socketcan::CanFrame::new(frame.id(), frame.data())
    };
    made.ok_or_else(|| LinkError::Io(std::io::Error::other("frame not representable")))
}

fn from_socketcan(frame: &socketcan::CanFrame) -> Option<RawFrame> {
    match frame {
        socketcan::CanFrame::Data(d) => match d.id() {
            Id::Standard(id) => RawFrame::standard(id.as_raw(), d.data()),
            Id::Extended(id) => RawFrame::extended(id.as_raw(), d.data()),
        },
        socketcan::CanFrame::Remote(r) => RawFrame::new_remote(r.id(), r.dlc()),
        socketcan::CanFrame::Error(_) => None,
    }
}

/// The nodes of a [`MemoryBus`]: (node id, its receive queue).
type Nodes = Arc<Mutex<Vec<(usize, mpsc::Sender<RawFrame>)>>>;

/// An in-process CAN bus: every frame a node sends reaches every other node, in order.
#[derive(Clone, Default)]
pub struct MemoryBus {
    nodes: Nodes,
    down: Arc<std::sync::atomic::AtomicBool>,
}

impl MemoryBus {
    pub fn new() -> MemoryBus {
        MemoryBus::default()
    }

    /// A new node on the bus.
    pub fn node(&self) -> MemoryLink {
        let (tx, rx) = mpsc::channel();
        let mut nodes = self.nodes.lock().unwrap_or_else(|p| p.into_inner());
        let id = nodes.len();
        nodes.push((id, tx));
        MemoryLink {
            id,
            rx,
            bus: self.clone(),
        }
    }

    /// Takes the bus down (every send and receive fails with [`LinkError::Down`]) or up.
    pub fn set_down(&self, down: bool) {
        self.down.store(down, std::sync::atomic::Ordering::SeqCst);
    }

    fn is_down(&self) -> bool {
        self.down.load(std::sync::atomic::Ordering::SeqCst)
    }
}

/// One node of a [`MemoryBus`].
pub struct MemoryLink {
    id: usize,
    rx: mpsc::Receiver<RawFrame>,
    bus: MemoryBus,
}

impl CanLink for MemoryLink {
    fn send(&mut self, frame: &RawFrame) -> Result<(), LinkError> {
        if self.bus.is_down() {
            return Err(LinkError::Down);
        }
        let nodes = self.bus.nodes.lock().unwrap_or_else(|p| p.into_inner());
        for (id, tx) in nodes.iter() {
            if *id != self.id {
                // A node that is gone has no receiver: like a node unplugged.
                let _ = tx.send(*frame);
            }
        }
        Ok(())
    }

    fn recv(&mut self, timeout: Duration) -> Result<Option<RawFrame>, LinkError> {
        if self.bus.is_down() {
            std::thread::sleep(timeout.min(Duration::from_millis(1)));
            return Err(LinkError::Down);
        }
        match self.rx.recv_timeout(timeout) {
            Ok(f) => Ok(Some(f)),
            Err(mpsc::RecvTimeoutError::Timeout) => Ok(None),
            Err(mpsc::RecvTimeoutError::Disconnected) => Ok(None),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn memory_bus_delivers_to_every_other_node_in_order() {
        let bus = MemoryBus::new();
        let (mut a, mut b, mut c) = (bus.node(), bus.node(), bus.node());
        let f1 = RawFrame::standard(0x100, &[1]).unwrap();
        let f2 = RawFrame::standard(0x020, &[2, 3]).unwrap();
        a.send(&f1).unwrap();
        a.send(&f2).unwrap();
        let zero = Duration::ZERO;
        for node in [&mut b, &mut c] {
            assert_eq!(node.recv(zero).unwrap(), Some(f1));
            assert_eq!(node.recv(zero).unwrap(), Some(f2));
            assert_eq!(node.recv(zero).unwrap(), None);
        }
        assert_eq!(a.recv(zero).unwrap(), None, "no echo of own frames");
        bus.set_down(true);
        assert!(matches!(b.send(&f1), Err(LinkError::Down)));
    }
}

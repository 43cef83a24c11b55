//! The HOVER wire protocol. Every message that crosses a process boundary is defined here.

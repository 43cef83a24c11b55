//! Multi-process integration and fault tests live under tests/.

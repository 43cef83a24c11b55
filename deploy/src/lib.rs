//! Checkpoint pull and verification, export, and the real-time policy runtime.

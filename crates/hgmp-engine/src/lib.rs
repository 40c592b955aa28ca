//! Engine (stub, being written).

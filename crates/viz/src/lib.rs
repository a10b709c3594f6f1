//! Pictures of maps and runs (to be written).

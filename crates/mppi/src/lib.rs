//! IA-MPPI (to be written).

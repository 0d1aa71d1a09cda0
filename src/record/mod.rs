//! Recording runs to MCAP files for Foxglove (no MuJoCo calls here).

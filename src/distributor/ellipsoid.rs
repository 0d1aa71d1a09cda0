//! STUB: ellipsoids (1)-(20).

//! Benchmark support for laserline (frames, peers).

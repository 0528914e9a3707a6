//! Range by triangulation (filled in by the range work).

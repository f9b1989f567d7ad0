//! Permalinks: a calibration packed into a URL fragment, and back.

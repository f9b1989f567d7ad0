//! Placeholder: filled by the raw-log work.

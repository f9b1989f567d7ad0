//! Placeholder: filled by the exporters work.

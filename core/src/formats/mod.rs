//! File formats: bytes or text in, core values out, and back. Serialization lives here, not in the types.

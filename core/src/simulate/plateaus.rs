//! Plateau tables made straight from a sensor model, without a raw log.

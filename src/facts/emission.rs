//! Emission of a light: intensity, exposure, color, temperature and size factor.

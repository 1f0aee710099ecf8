//! The schema registry: UsdLux and the schemas lights touch, as data extracted from usd-core.

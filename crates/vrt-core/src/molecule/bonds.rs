//! Bonds from distances (being written).

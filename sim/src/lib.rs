//! The plant. (being written)

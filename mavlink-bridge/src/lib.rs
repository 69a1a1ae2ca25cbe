//! MAVLink endpoint. (being written)

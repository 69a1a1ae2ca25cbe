//! Scenario and mission files. (being written)

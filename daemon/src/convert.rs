//! Conversions between the wire messages of `clearway-proto` and the planner's domain types.

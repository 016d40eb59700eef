//! The Zenoh adapter: config, world-model ingestion, command handling, publishing.

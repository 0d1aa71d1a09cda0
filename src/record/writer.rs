//! [`Recorder`]: writes one run to an MCAP file (`DIR/run.mcap`) with JSON channels (our own
//! records, each with a JSON Schema) and Foxglove channels (official protobuf schemas).
//!
//! Time: every message's `log_time` and `publish_time` is the simulation time in nanoseconds
//! since the start of the run (not wall-clock time). Messages must arrive in time order
//! across all channels (equal times are fine); an earlier time is an `Err`.
//!
//! Durability: the file is written in chunks of about [`RecordOptions::chunk_size`]
//! uncompressed bytes. When a chunk is full the recorder closes it and hands it to the
//! operating system (`flush`), so a process that is killed loses at most the open chunk: a
//! killed run's file holds every earlier chunk and can be repaired with
//! [`crate::record::recover()`]. Every chunk holds messages: schema and channel records go
//! into the chunk of the first message written after them, so each chunk index's time range
//! is that of real messages. (Data still in the OS page cache is lost only if the machine
//! itself goes down; the recorder does not `fsync`.)

mod channels;
mod recorder;

pub use channels::{ChannelId, JsonProblem, encode_json};
pub use recorder::{Compression, DEFAULT_CHUNK_SIZE, RecordOptions, RecordStats, Recorder};

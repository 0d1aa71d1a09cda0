//! The channels of a [`Recorder`] and the messages written on them: [`ChannelId`], JSON and
//! Foxglove channels, the writes (in time order, ns of simulation time, checked against the
//! channel's kind), and [`encode_json`], which refuses NaN and infinities.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Serialize;

use super::recorder::Recorder;
use crate::record::error::RecordError;
use crate::record::finite::first_non_finite;
use crate::record::schema_check::foxglove_schema_problems;

/// A channel of one [`Recorder`], returned by [`Recorder::json_channel`] or
/// [`Recorder::foxglove_channel`]. It is the MCAP channel id.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub struct ChannelId(pub u16);

/// What a channel carries, checked on every write.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Kind {
    /// JSON messages with a JSON Schema.
    Json,
    /// Protobuf with this official schema name (`foxglove.FrameTransforms`) and the Rust type
    /// that encodes it (compared on every write; cheaper than rebuilding the schema).
    Foxglove(String, &'static str),
}

/// One channel of a [`Recorder`]: its topic, what it carries and its message count so far.
#[derive(Debug)]
pub(super) struct ChannelInfo {
    pub(super) topic: String,
    pub(super) kind: Kind,
    pub(super) count: u64,
}

/// A schema or channel record not yet written (see [`Recorder::write_pending`]).
#[derive(Debug)]
pub(super) enum Pending {
    Schema { id: u16, name: String, encoding: String, data: Vec<u8> },
    Channel { id: u16, schema_id: u16, topic: String, message_encoding: String },
}

/// Record framing: opcode (1) + length (8).
const RECORD_OVERHEAD: u64 = 9;
/// Message record header: channel id, sequence, log time, publish time.
const MESSAGE_HEADER: u64 = 2 + 4 + 8 + 8;

impl Recorder {
    /// Adds a channel of JSON messages (message encoding `json`) described by a JSON Schema
    /// (schema encoding `jsonschema`, named `schema_name`).
    ///
    /// # Errors
    /// [`RecordError::Channel`] if the topic is taken, the schema is not a JSON object, or
    /// Foxglove's schema parser would refuse it (and drop the topic):
    /// `crate::record::schema_check` names the fields; I/O errors as in [`Recorder::create`].
    pub fn json_channel(
        &mut self,
        topic: &str,
        schema_name: &str,
        json_schema: &serde_json::Value,
    ) -> Result<ChannelId, RecordError> {
        if !json_schema.is_object() {
            return Err(self.channel_error(topic, "a JSON Schema must be an object"));
        }
        let problems = foxglove_schema_problems(json_schema);
        if !problems.is_empty() {
            let list: Vec<String> = problems.iter().map(ToString::to_string).collect();
            return Err(self.channel_error(
                topic,
                &format!(
                    "Foxglove's JSON Schema parser would refuse schema `{schema_name}` and drop the \
                     topic: {}; give every field a `type` (nested objects `properties`, arrays \
                     `items`)",
                    list.join("; ")
                ),
            ));
        }
        let data = serde_json::to_vec(json_schema)
            .map_err(|e| self.channel_error(topic, &format!("cannot serialise the schema: {e}")))?;
        self.add_channel(topic, schema_name, "jsonschema", &data, "json", Kind::Json)
    }

    /// Adds a channel of an official Foxglove message type `T` (e.g.
    /// `foxglove::schemas::FrameTransforms`): protobuf messages, schema name, encoding and
    /// descriptor taken from `T`.
    ///
    /// # Errors
    /// [`RecordError::Channel`] if the topic is taken or `T` has no schema.
    pub fn foxglove_channel<T: foxglove::Encode>(
        &mut self,
        topic: &str,
    ) -> Result<ChannelId, RecordError> {
        let Some(schema) = T::get_schema() else {
            return Err(self.channel_error(topic, "the message type has no schema"));
        };
        let encoding = T::get_message_encoding();
        let kind = Kind::Foxglove(schema.name.clone(), std::any::type_name::<T>());
        self.add_channel(topic, &schema.name, &schema.encoding, &schema.data, &encoding, kind)
    }

    fn add_channel(
        &mut self,
        topic: &str,
        schema_name: &str,
        schema_encoding: &str,
        schema_data: &[u8],
        message_encoding: &str,
        kind: Kind,
    ) -> Result<ChannelId, RecordError> {
        if self.channels.values().any(|c| c.topic == topic) {
            return Err(self.channel_error(topic, "a channel with this topic exists already"));
        }
        self.writer_mut()?;
        // Ids as the `mcap` writer would give them (schemas deduplicated by content, both
        // from 1); the records are written just before the next message (`write_pending`).
        let key = (schema_name.to_string(), schema_encoding.to_string(), schema_data.to_vec());
        let schema_id = match self.schema_ids.get(&key) {
            Some(&id) => id,
            None => {
                let id = u16::try_from(self.schema_ids.len() + 1)
                    .map_err(|_| self.channel_error(topic, "too many schemas (65535)"))?;
                self.schema_ids.insert(key, id);
                self.pending.push(Pending::Schema {
                    id,
                    name: schema_name.to_string(),
                    encoding: schema_encoding.to_string(),
                    data: schema_data.to_vec(),
                });
                id
            }
        };
        let id = u16::try_from(self.channels.len() + 1)
            .map_err(|_| self.channel_error(topic, "too many channels (65535)"))?;
        self.pending.push(Pending::Channel {
            id,
            schema_id,
            topic: topic.to_string(),
            message_encoding: message_encoding.to_string(),
        });
        self.channels.insert(id, ChannelInfo { topic: topic.to_string(), kind, count: 0 });
        Ok(ChannelId(id))
    }

    /// Writes the schema and channel records added since the last message, into the chunk
    /// the next message goes to (so that every chunk holds messages and its index's time
    /// range is that of real messages; a file whose channels never get a message has them
    /// in a last chunk of their own, written by `finish`).
    pub(super) fn write_pending(&mut self) -> Result<(), RecordError> {
        if self.pending.is_empty() {
            return Ok(());
        }
        let path = self.path.clone();
        let pending = std::mem::take(&mut self.pending);
        let writer = self.writer_mut()?;
        let mut bytes = 0u64;
        for p in pending {
            match p {
                Pending::Schema { id, name, encoding, data } => {
                    writer
                        .add_schema_with_id(id, &name, &encoding, &data)
                        .map_err(|e| RecordError::from_mcap(&path, e))?;
                    bytes += RECORD_OVERHEAD + 8 + (name.len() + encoding.len() + data.len()) as u64;
                }
                Pending::Channel { id, schema_id, topic, message_encoding } => {
                    writer
                        .add_channel_with_id(id, schema_id, &topic, &message_encoding, &BTreeMap::new())
                        .map_err(|e| RecordError::from_mcap(&path, e))?;
                    bytes += RECORD_OVERHEAD + 16 + (topic.len() + message_encoding.len()) as u64;
                }
            }
        }
        self.chunk_bytes += bytes;
        Ok(())
    }

    /// Writes `value` as one JSON message on `channel` at simulation time `log_time_ns`.
    ///
    /// # Errors
    /// [`RecordError::NonFinite`] naming the field if any number is NaN or infinite (nothing
    /// is written); [`RecordError::OutOfOrder`] if `log_time_ns` is earlier than the previous
    /// message's; [`RecordError::Channel`] if `channel` is not a JSON channel of this
    /// recorder; I/O errors.
    pub fn write_json<T: Serialize + ?Sized>(
        &mut self,
        channel: ChannelId,
        log_time_ns: u64,
        value: &T,
    ) -> Result<(), RecordError> {
        self.check_channel(channel, None)?;
        self.check_order(channel, log_time_ns)?;
        let mut data = std::mem::take(&mut self.scratch);
        let result = match encode_json(value, &mut data) {
            Ok(()) => self.write_raw(channel, log_time_ns, &data),
            Err(problem) => Err(problem.into_error(&self.path, self.topic(channel))),
        };
        self.scratch = data;
        result
    }

    /// Writes an already encoded message (JSON from [`encode_json`], or a Foxglove message's
    /// protobuf bytes) on `channel` at `log_time_ns`: the path of a writer thread
    /// (`crate::record::background`) whose producer encodes and checks the values.
    ///
    /// # Errors
    /// [`RecordError::OutOfOrder`], [`RecordError::Channel`] for an unknown channel; I/O
    /// errors.
    pub fn write_encoded(&mut self, channel: ChannelId, log_time_ns: u64, data: &[u8]) -> Result<(), RecordError> {
        if !self.channels.contains_key(&channel.0) {
            return Err(self.channel_error(&format!("#{}", channel.0), "no such channel in this recorder"));
        }
        self.check_order(channel, log_time_ns)?;
        self.write_raw(channel, log_time_ns, data)
    }

    /// Writes one Foxglove message on `channel` (made by [`Recorder::foxglove_channel`] with
    /// the same `T`) at simulation time `log_time_ns`.
    ///
    /// # Errors
    /// As [`Recorder::write_json`], less the finiteness check (protobuf has NaN; the builders
    /// in [`crate::record::foxglove`] never produce it).
    pub fn write_foxglove<T: foxglove::Encode>(
        &mut self,
        channel: ChannelId,
        log_time_ns: u64,
        message: &T,
    ) -> Result<(), RecordError> {
        self.check_channel(channel, Some(std::any::type_name::<T>()))?;
        self.check_order(channel, log_time_ns)?;
        let mut data = std::mem::take(&mut self.scratch);
        data.clear();
        let result = match message.encode(&mut data) {
            Ok(_) => self.write_raw(channel, log_time_ns, &data),
            Err(e) => Err(RecordError::Encode { path: self.path.clone(), topic: self.topic(channel), reason: e.to_string() }),
        };
        self.scratch = data;
        result
    }

    /// The topic of `channel` (for error messages; `#id` when there is none).
    pub fn topic(&self, channel: ChannelId) -> String {
        self.channels.get(&channel.0).map_or_else(|| format!("#{}", channel.0), |c| c.topic.clone())
    }

    /// `channel` exists and is of the wanted kind: JSON (`foxglove_type` None) or the
    /// Foxglove channel of the Rust type `foxglove_type`. Allocates only on error.
    fn check_channel(&self, channel: ChannelId, foxglove_type: Option<&'static str>) -> Result<(), RecordError> {
        let Some(info) = self.channels.get(&channel.0) else {
            return Err(self.channel_error(&format!("#{}", channel.0), "no such channel in this recorder"));
        };
        let reason = match (&info.kind, foxglove_type) {
            (Kind::Json, None) => return Ok(()),
            (Kind::Foxglove(_, ty), Some(want)) if *ty == want => return Ok(()),
            (Kind::Json, Some(_)) => "is a JSON channel: use write_json".to_string(),
            (Kind::Foxglove(name, _), None) => format!("is a Foxglove `{name}` channel: use write_foxglove"),
            (Kind::Foxglove(name, _), Some(got)) => format!("carries `{name}`, not `{got}`"),
        };
        Err(self.channel_error(&info.topic, &reason))
    }

    fn check_order(&self, channel: ChannelId, log_time_ns: u64) -> Result<(), RecordError> {
        match self.last_log_time {
            Some(previous_ns) if log_time_ns < previous_ns => Err(RecordError::OutOfOrder {
                path: self.path.clone(),
                topic: self.topic(channel),
                log_time_ns,
                previous_ns,
            }),
            _ => Ok(()),
        }
    }

    fn write_raw(
        &mut self,
        channel: ChannelId,
        log_time_ns: u64,
        data: &[u8],
    ) -> Result<(), RecordError> {
        let count = self.channels.get(&channel.0).map_or(0, |c| c.count);
        let header = mcap::records::MessageHeader {
            channel_id: channel.0,
            // Per-channel message number, from 0 (wraps after 2^32 messages).
            sequence: count as u32,
            log_time: log_time_ns,
            publish_time: log_time_ns,
        };
        self.write_pending()?;
        let writer = self.writer.as_mut().expect("checked by check_channel's caller");
        if let Err(e) = writer.write_to_known_channel(&header, data) {
            return Err(RecordError::from_mcap(&self.path, e));
        }
        let info = self.channels.get_mut(&channel.0).expect("checked by check_channel");
        info.count += 1;
        self.last_log_time = Some(log_time_ns);
        self.time_range = Some(match self.time_range {
            None => (log_time_ns, log_time_ns),
            Some((first, _)) => (first, log_time_ns),
        });
        self.after_write(RECORD_OVERHEAD + MESSAGE_HEADER + data.len() as u64)
    }
}

/// Why a value cannot be written as JSON.
#[derive(Debug, Clone, PartialEq)]
pub enum JsonProblem {
    /// A NaN or infinite number at this field path.
    NonFinite { field: String, value: f64 },
    /// serde could not serialise the value.
    Encode(String),
}

impl JsonProblem {
    /// The [`RecordError`] of this problem on `topic` of the file `path`.
    pub fn into_error(self, path: &Path, topic: String) -> RecordError {
        match self {
            JsonProblem::NonFinite { field, value } => RecordError::NonFinite { path: path.to_owned(), topic, field, value },
            JsonProblem::Encode(reason) => RecordError::Encode { path: path.to_owned(), topic, reason },
        }
    }
}

/// Serialise `value` as JSON into `out` (cleared first), refusing NaN and infinities (which
/// serde_json would write as `null`). Only a message with a `null` in it can hold one, so
/// only then does the slower walk of `record::finite::first_non_finite` run to tell a real `None` from a
/// non-finite number.
///
/// # Errors
/// `JsonProblem` naming the field.
pub fn encode_json<T: Serialize + ?Sized>(value: &T, out: &mut Vec<u8>) -> Result<(), JsonProblem> {
    out.clear();
    serde_json::to_writer(&mut *out, value).map_err(|e| JsonProblem::Encode(e.to_string()))?;
    if memchr::memmem::find(out, b"null").is_some() {
        match first_non_finite(value) {
            Ok(None) => {}
            Ok(Some(at)) => return Err(JsonProblem::NonFinite { field: at.field, value: at.value }),
            Err(reason) => return Err(JsonProblem::Encode(reason)),
        }
    }
    Ok(())
}

//! A writer thread for a [`Recorder`]: the producer (the simulation loop) sends either encoded
//! bytes ([`Background::send`]) or owned values the thread encodes ([`Background::send_deferred`]
//! with [`Json`] or [`Proto`]: JSON with the finiteness check, Foxglove protobuf); the thread
//! owns the recorder and does the encoding, MCAP framing, zstd compression, checksums and file
//! writes. On a machine with a spare core this takes most of the recording's cost off the loop
//! (see `benches/run.rs`); the file is byte-for-byte the one the recorder would write
//! directly.
//!
//! Nothing is lost on a failure: the queue is bounded ([`DEFAULT_QUEUE`] batches of
//! [`BATCH`] messages, a few tens of milliseconds of a run), so a killed process loses at
//! most the open chunk plus the queue;
//! a write error in the thread (full disk) is returned by the next [`Background::send`] or
//! by [`Background::finish`], naming the file and the OS error.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::JoinHandle;

use super::error::RecordError;
use serde::Serialize;

use super::writer::{ChannelId, JsonProblem, RecordStats, Recorder, encode_json};

/// Batches that may wait for the writer thread.
pub const DEFAULT_QUEUE: usize = 8;
/// Messages per batch: one thread hand-over per batch (a hand-over per message costs more
/// in wake-ups than the writing it saves).
pub const BATCH: usize = 32;

/// A message whose encoding is left to the writer thread (JSON or protobuf), so that the
/// producer only moves the values.
pub trait Deferred: Send {
    /// Encode into `out` (cleared first).
    ///
    /// # Errors
    /// `JsonProblem` naming the field (a non-finite number) or the encoder's error.
    fn encode_into(self: Box<Self>, out: &mut Vec<u8>) -> Result<(), JsonProblem>;
}

/// A value encoded as JSON ([`encode_json`]: non-finite numbers refused) by the thread.
pub struct Json<T>(pub T);

impl<T: Serialize + Send> Deferred for Json<T> {
    fn encode_into(self: Box<Self>, out: &mut Vec<u8>) -> Result<(), JsonProblem> {
        encode_json(&self.0, out)
    }
}

/// An official Foxglove message encoded (protobuf) by the thread.
pub struct Proto<T>(pub T);

impl<T: foxglove::Encode + Send> Deferred for Proto<T> {
    fn encode_into(self: Box<Self>, out: &mut Vec<u8>) -> Result<(), JsonProblem> {
        out.clear();
        self.0.encode(out).map(|_| ()).map_err(|e| JsonProblem::Encode(e.to_string()))
    }
}

/// A Foxglove message that the writer thread also *builds* (from the values the closure
/// owns), then encodes: for messages whose construction costs more than copying their inputs
/// (transforms of every body, ellipsoids).
pub struct Build<F>(pub F);

impl<M: foxglove::Encode, F: FnOnce() -> M + Send> Deferred for Build<F> {
    fn encode_into(self: Box<Self>, out: &mut Vec<u8>) -> Result<(), JsonProblem> {
        out.clear();
        (self.0)().encode(out).map(|_| ()).map_err(|e| JsonProblem::Encode(e.to_string()))
    }
}

enum Payload {
    Bytes(Vec<u8>),
    Deferred(Box<dyn Deferred>),
}

type Message = (ChannelId, u64, Payload);

enum Cmd {
    Messages(Vec<Message>),
    Metadata { name: String, entries: BTreeMap<String, String> },
}

/// A [`Recorder`] running on its own thread. Create it after the channels (and the first
/// metadata) are added; send encoded messages in time order; [`Background::finish`] writes
/// the summary and indexes and returns the recorder's statistics.
pub struct Background {
    path: PathBuf,
    tx: Option<SyncSender<Cmd>>,
    handle: Option<JoinHandle<Result<RecordStats, RecordError>>>,
    /// Buffers returned by the thread, reused for the next messages.
    spare: Receiver<Vec<u8>>,
    /// Messages not yet handed over.
    pending: Vec<Message>,
}

fn serve(mut rec: Recorder, rx: Receiver<Cmd>, spare: SyncSender<Vec<u8>>) -> Result<RecordStats, RecordError> {
    let mut scratch = Vec::with_capacity(4096);
    for cmd in rx {
        match cmd {
            Cmd::Messages(batch) => {
                for (channel, log_time_ns, payload) in batch {
                    match payload {
                        Payload::Bytes(data) => {
                            rec.write_encoded(channel, log_time_ns, &data)?;
                            let _ = spare.try_send(data);
                        }
                        Payload::Deferred(value) => {
                            if let Err(p) = value.encode_into(&mut scratch) {
                                return Err(p.into_error(rec.path(), rec.topic(channel)));
                            }
                            rec.write_encoded(channel, log_time_ns, &scratch)?;
                        }
                    }
                }
            }
            Cmd::Metadata { name, entries } => rec.metadata(&name, entries)?,
        }
    }
    rec.finish()
}

impl Background {
    /// Move `rec` onto a writer thread with a queue of `queue` messages.
    ///
    /// # Errors
    /// [`RecordError::Io`] when the thread cannot be started.
    pub fn spawn(rec: Recorder, queue: usize) -> Result<Background, RecordError> {
        let path = rec.path().to_owned();
        let (tx, rx) = sync_channel(queue.max(1));
        let (spare_tx, spare) = sync_channel(BATCH * (queue.max(1) + 1));
        let handle = std::thread::Builder::new()
            .name("coload-mcap".into())
            .spawn(move || serve(rec, rx, spare_tx))
            .map_err(|e| RecordError::io(&path, e))?;
        Ok(Background { path, tx: Some(tx), handle: Some(handle), spare, pending: Vec::with_capacity(BATCH) })
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// An empty buffer to encode the next message into (recycled from written messages).
    pub fn buffer(&self) -> Vec<u8> {
        let mut b = self.spare.try_recv().unwrap_or_default();
        b.clear();
        b
    }

    fn send_cmd(&mut self, cmd: Cmd) -> Result<(), RecordError> {
        let Some(tx) = self.tx.as_ref() else {
            return Err(RecordError::Channel { path: self.path.clone(), topic: String::new(), reason: "the recorder is finished already".into() });
        };
        if tx.send(cmd).is_ok() {
            return Ok(());
        }
        // The thread stopped: it failed; its error says why.
        self.tx = None;
        Err(self.join().err().unwrap_or_else(|| RecordError::Channel {
            path: self.path.clone(),
            topic: String::new(),
            reason: "the writer thread stopped".into(),
        }))
    }

    /// Queue one encoded message (see [`Recorder::write_encoded`]); messages go to the thread
    /// in batches of [`BATCH`].
    ///
    /// # Errors
    /// The writer thread's error (I/O, out of order), once it has failed.
    pub fn send(&mut self, channel: ChannelId, log_time_ns: u64, data: Vec<u8>) -> Result<(), RecordError> {
        self.pending.push((channel, log_time_ns, Payload::Bytes(data)));
        if self.pending.len() >= BATCH { self.hand_over() } else { Ok(()) }
    }

    /// Queue a message the thread encodes ([`Json`], [`Proto`]); an encoding error (a
    /// non-finite number, naming the field) comes back like an I/O error.
    ///
    /// # Errors
    /// As [`Background::send`].
    pub fn send_deferred(&mut self, channel: ChannelId, log_time_ns: u64, value: Box<dyn Deferred>) -> Result<(), RecordError> {
        self.pending.push((channel, log_time_ns, Payload::Deferred(value)));
        if self.pending.len() >= BATCH { self.hand_over() } else { Ok(()) }
    }

    fn hand_over(&mut self) -> Result<(), RecordError> {
        if self.pending.is_empty() {
            return Ok(());
        }
        let batch = std::mem::replace(&mut self.pending, Vec::with_capacity(BATCH));
        self.send_cmd(Cmd::Messages(batch))
    }

    /// Queue a metadata record.
    ///
    /// # Errors
    /// As [`Background::send`].
    pub fn metadata(&mut self, name: &str, entries: BTreeMap<String, String>) -> Result<(), RecordError> {
        self.hand_over()?;
        self.send_cmd(Cmd::Metadata { name: name.to_owned(), entries })
    }

    fn join(&mut self) -> Result<RecordStats, RecordError> {
        match self.handle.take() {
            Some(h) => h.join().unwrap_or_else(|_| {
                Err(RecordError::Channel { path: self.path.clone(), topic: String::new(), reason: "the writer thread panicked".into() })
            }),
            None => Err(RecordError::Channel { path: self.path.clone(), topic: String::new(), reason: "the recorder is finished already".into() }),
        }
    }

    /// Write everything queued, then the summary and indexes; wait for the thread.
    ///
    /// # Errors
    /// The first error of the writer thread.
    pub fn finish(mut self) -> Result<RecordStats, RecordError> {
        self.hand_over()?;
        self.tx = None;
        self.join()
    }
}

impl Drop for Background {
    /// Finishes the file (best effort) when dropped without [`Background::finish`].
    fn drop(&mut self) {
        let _ = self.hand_over();
        self.tx = None;
        if self.handle.is_some() {
            let _ = self.join();
        }
    }
}

//! MCAP recordings with ROS 2 channels, in the form `ros2 bag record` writes them: the
//! profile `ros2`, one schema per message type in `ros2msg` (its definition with those it
//! uses), messages in CDR with their encapsulation header. Foxglove, rosbag2's MCAP storage,
//! and the Python `mcap` and `rosbags` readers open them.
//!
//! [`BagWriter`] writes on the calling thread; [`Background`] moves it to a thread of its
//! own, so that whoever records (a control loop) never waits for the disk. The file is
//! written without a user-space buffer: each chunk reaches the operating system when it is
//! complete, so a process killed while recording leaves a file that is readable up to its
//! last complete chunk. [`BagWriter::finish`] writes the summary and the index.

use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

use byteorder::LittleEndian;
use ros2_msgs::msgs::{RosType, type_name};

/// Why a recording could not be written; names the file.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {message}")]
pub struct BagError {
    /// The file.
    pub path: PathBuf,
    /// Why.
    pub message: String,
}

/// `m` in CDR, little endian, after the 4-byte encapsulation header.
pub fn encode<M: serde::Serialize>(m: &M) -> Result<Vec<u8>, String> {
    let mut data = vec![0x00, 0x01, 0x00, 0x00];
    data.extend(cdr_encoding::to_vec::<M, LittleEndian>(m).map_err(|e| e.to_string())?);
    Ok(data)
}

/// A recording being written.
pub struct BagWriter {
    path: PathBuf,
    writer: mcap::Writer<File>,
    schemas: HashMap<String, u16>,
    sequence: u32,
}

impl BagWriter {
    /// A new recording at `path`, by `library`, in chunks of `chunk_bytes`.
    pub fn create(path: &Path, library: &str, chunk_bytes: u64) -> Result<Self, BagError> {
        let err = |m: String| BagError {
            path: path.to_path_buf(),
            message: m,
        };
        let file = File::create(path).map_err(|e| err(e.to_string()))?;
        let writer = mcap::WriteOptions::new()
            .profile("ros2")
            .library(library)
            .compression(None)
            .chunk_size(Some(chunk_bytes))
            .create(file)
            .map_err(|e| err(e.to_string()))?;
        Ok(Self {
            path: path.to_path_buf(),
            writer,
            schemas: HashMap::new(),
            sequence: 0,
        })
    }

    fn err(&self, e: impl std::fmt::Display) -> BagError {
        BagError {
            path: self.path.clone(),
            message: e.to_string(),
        }
    }

    /// A channel on `topic` of `M`'s type; its id for [`BagWriter::write`].
    pub fn channel<M: RosType>(&mut self, topic: &str) -> Result<u16, BagError> {
        let ty = type_name::<M>();
        let schema = match self.schemas.get(&ty) {
            Some(&id) => id,
            None => {
                let id = self
                    .writer
                    .add_schema(&ty, "ros2msg", M::DEFINITION.as_bytes())
                    .map_err(|e| self.err(e))?;
                self.schemas.insert(ty, id);
                id
            }
        };
        self.writer
            .add_channel(schema, topic, "cdr", &BTreeMap::new())
            .map_err(|e| self.err(e))
    }

    /// One message of `channel`: `cdr` ([`encode`]) logged at `log_ns` and published at
    /// `publish_ns` (ns).
    pub fn write(
        &mut self,
        channel: u16,
        log_ns: u64,
        publish_ns: u64,
        cdr: &[u8],
    ) -> Result<(), BagError> {
        self.sequence += 1;
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: self.sequence,
            log_time: log_ns,
            publish_time: publish_ns,
        };
        self.writer
            .write_to_known_channel(&header, cdr)
            .map_err(|e| self.err(e))
    }

    /// [`encode`] and [`BagWriter::write`] with the same time for both.
    pub fn message<M: serde::Serialize>(
        &mut self,
        channel: u16,
        time_ns: u64,
        m: &M,
    ) -> Result<(), BagError> {
        let data = encode(m).map_err(|e| self.err(e))?;
        self.write(channel, time_ns, time_ns, &data)
    }

    /// A metadata record `name` of `entries`.
    pub fn metadata(
        &mut self,
        name: &str,
        entries: BTreeMap<String, String>,
    ) -> Result<(), BagError> {
        let m = mcap::records::Metadata {
            name: name.into(),
            metadata: entries,
        };
        self.writer.write_metadata(&m).map_err(|e| self.err(e))
    }

    /// Writes the last chunk, the summary and the index, and closes the file.
    pub fn finish(mut self) -> Result<(), BagError> {
        self.writer.finish().map(|_| ()).map_err(|e| self.err(e))
    }
}

/// What a [`Background`] writer is sent.
enum Job {
    Message {
        channel: u16,
        log_ns: u64,
        publish_ns: u64,
        cdr: Vec<u8>,
    },
    Metadata(String, BTreeMap<String, String>),
}

/// The queue between the recording's caller and its writer thread.
#[derive(Default)]
struct Queue {
    jobs: Mutex<Vec<Job>>,
    /// Set by [`Background::finish`]: write what is queued, then the summary.
    finish: AtomicBool,
    /// Set by the writer on its first error: nothing more is taken.
    failed: AtomicBool,
}

/// How often the writer thread takes what is queued.
pub const DRAIN_PERIOD: std::time::Duration = std::time::Duration::from_millis(10);

/// A [`BagWriter`] on a thread of its own: [`Background::send`] queues a message and returns
/// at once, without a system call, so that a control loop neither waits for the disk nor
/// wakes the writer; the writer takes what is queued every [`DRAIN_PERIOD`]. The first write
/// error stops the writing; [`Background::finish`] returns it.
pub struct Background {
    queue: Arc<Queue>,
    thread: Option<JoinHandle<Result<(), BagError>>>,
}

fn run_jobs(writer: &mut BagWriter, jobs: Vec<Job>) -> Result<(), BagError> {
    for job in jobs {
        match job {
            Job::Message {
                channel,
                log_ns,
                publish_ns,
                cdr,
            } => writer.write(channel, log_ns, publish_ns, &cdr)?,
            Job::Metadata(name, entries) => writer.metadata(&name, entries)?,
        }
    }
    Ok(())
}

impl Background {
    /// Moves `writer` (its channels added) to a new thread.
    pub fn start(mut writer: BagWriter) -> Self {
        let queue = Arc::new(Queue::default());
        let shared = Arc::clone(&queue);
        let thread = std::thread::Builder::new()
            .name("recording".into())
            .spawn(move || {
                let take =
                    || std::mem::take(&mut *shared.jobs.lock().unwrap_or_else(|e| e.into_inner()));
                loop {
                    let last = shared.finish.load(Ordering::Acquire);
                    if let Err(e) = run_jobs(&mut writer, take()) {
                        shared.failed.store(true, Ordering::Release);
                        drop(take());
                        return Err(e);
                    }
                    if last {
                        return writer.finish();
                    }
                    std::thread::sleep(DRAIN_PERIOD);
                }
            })
            .expect("spawning the recording thread");
        Self {
            queue,
            thread: Some(thread),
        }
    }

    fn push(&self, job: Job) -> bool {
        if self.queue.failed.load(Ordering::Acquire) || self.thread.is_none() {
            return false;
        }
        self.queue
            .jobs
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(job);
        true
    }

    /// Queues one message ([`encode`]); false when the writer has stopped on an error.
    pub fn send(&self, channel: u16, log_ns: u64, publish_ns: u64, cdr: Vec<u8>) -> bool {
        self.push(Job::Message {
            channel,
            log_ns,
            publish_ns,
            cdr,
        })
    }

    /// Queues a metadata record.
    pub fn metadata(&self, name: &str, entries: BTreeMap<String, String>) -> bool {
        self.push(Job::Metadata(name.into(), entries))
    }

    /// Writes what is queued, then the summary and the index; the first error, if any.
    pub fn finish(mut self) -> Result<(), BagError> {
        self.stop()
    }

    fn stop(&mut self) -> Result<(), BagError> {
        self.queue.finish.store(true, Ordering::Release);
        match self.thread.take().map(JoinHandle::join) {
            Some(Ok(r)) => r,
            Some(Err(_)) => Err(BagError {
                path: PathBuf::new(),
                message: "the recording thread panicked".into(),
            }),
            None => Ok(()),
        }
    }
}

impl Drop for Background {
    fn drop(&mut self) {
        let _ = self.stop();
    }
}

/// One message of a recording.
#[derive(Clone, Debug)]
pub struct Recorded {
    /// Its channel's topic.
    pub topic: String,
    /// Its ROS type, e.g. `sensor_msgs/msg/LaserScan` (the schema's name).
    pub type_name: String,
    /// When it was logged (ns).
    pub log_ns: u64,
    /// When it was published (ns).
    pub publish_ns: u64,
    /// CDR with the encapsulation header.
    pub cdr: Vec<u8>,
}

impl Recorded {
    /// The message as `M`, or why it is none: another type, or CDR that does not decode.
    pub fn decode<M: RosType + serde::de::DeserializeOwned>(&self) -> Result<M, String> {
        let want = type_name::<M>();
        if self.type_name != want {
            return Err(format!(
                "{}: the message is a {}, not a {want}",
                self.topic, self.type_name
            ));
        }
        decode(&self.cdr).map_err(|e| format!("{}: {e}", self.topic))
    }
}

/// `M` from CDR with its encapsulation header (little or big endian).
pub fn decode<M: serde::de::DeserializeOwned>(cdr: &[u8]) -> Result<M, String> {
    let (header, body) = cdr
        .split_at_checked(4)
        .ok_or("CDR shorter than its 4-byte header")?;
    let r = match header[1] {
        0x01 => cdr_encoding::from_bytes::<M, LittleEndian>(body),
        0x00 => cdr_encoding::from_bytes::<M, byteorder::BigEndian>(body),
        k => {
            return Err(format!(
                "CDR encapsulation {k:#04x}: valid are 0x00 and 0x01"
            ));
        }
    };
    r.map(|(m, _)| m).map_err(|e| e.to_string())
}

/// A recording read back: its messages in the order they were written, its metadata, and
/// whether it ended before its summary.
#[derive(Clone, Debug, Default)]
pub struct Recording {
    /// Every message, in file order.
    pub messages: Vec<Recorded>,
    /// The metadata records by name.
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// Why the file ends early, when it does: a writer that did not finish (killed), or a
    /// damaged record. Everything before it is in `messages`.
    pub truncated: Option<String>,
}

/// Reads the MCAP file at `path`: every message up to the end, or up to where a file that
/// was not finished stops (then [`Recording::truncated`] says so).
pub fn read(path: &Path) -> Result<Recording, BagError> {
    let err = |m: String| BagError {
        path: path.to_path_buf(),
        message: m,
    };
    let bytes = std::fs::read(path).map_err(|e| err(e.to_string()))?;
    if !bytes.starts_with(mcap::MAGIC) {
        return Err(err("not an MCAP file (no magic at its start)".into()));
    }
    let mut schemas: HashMap<u16, String> = HashMap::new();
    let mut channels: HashMap<u16, (String, String)> = HashMap::new();
    let mut out = Recording::default();
    let mut ended = false;
    let records = mcap::read::ChunkFlattener::new_with_options(
        &bytes,
        mcap::read::Options::IgnoreEndMagic.into(),
    )
    .map_err(|e| err(e.to_string()))?;
    for r in records {
        let r = match r {
            Ok(r) => r,
            Err(e) => {
                out.truncated = Some(format!("the file ends early ({e})"));
                break;
            }
        };
        use mcap::records::Record;
        match r {
            Record::Schema { header, .. } => {
                schemas.insert(header.id, header.name);
            }
            Record::Channel(c) => {
                let ty = schemas.get(&c.schema_id).cloned().unwrap_or_default();
                channels.insert(c.id, (c.topic, ty));
            }
            Record::Message { header, data } => {
                let (topic, type_name) =
                    channels.get(&header.channel_id).cloned().ok_or_else(|| {
                        err(format!(
                            "message on channel {} before its channel",
                            header.channel_id
                        ))
                    })?;
                out.messages.push(Recorded {
                    topic,
                    type_name,
                    log_ns: header.log_time,
                    publish_ns: header.publish_time,
                    cdr: data.into_owned(),
                });
            }
            Record::Metadata(m) => {
                out.metadata.insert(m.name, m.metadata);
            }
            Record::DataEnd(_) | Record::Footer(_) => ended = true,
            _ => {}
        }
    }
    if out.truncated.is_none() && !ended {
        out.truncated = Some("the file ends before its data-end record".into());
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ros2_msgs::msgs::{Int32, Twist};

    #[test]
    fn a_background_recording_holds_every_message_in_order_with_its_schema_once() {
        let dir = std::env::temp_dir().join(format!("ros2-bag-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("t.mcap");
        let mut w = BagWriter::create(&path, "test", 4096).unwrap();
        let a = w.channel::<Twist>("/cmd_vel").unwrap();
        let b = w.channel::<Twist>("/other").unwrap();
        let c = w.channel::<Int32>("/status").unwrap();
        let bg = Background::start(w);
        for k in 0..100u64 {
            assert!(bg.send(a, k, k, encode(&Twist::planar(k as f64, 0.0)).unwrap()));
            assert!(bg.send(c, k, k, encode(&Int32 { data: k as i32 }).unwrap()));
        }
        assert!(bg.send(b, 100, 100, encode(&Twist::default()).unwrap()));
        assert!(bg.metadata("params", BTreeMap::from([("k".into(), "1".into())])));
        bg.finish().unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
        assert_eq!(summary.schemas.len(), 2, "Twist once, Int32 once");
        assert_eq!(summary.channels.len(), 3);
        let msgs: Vec<_> = mcap::MessageStream::new(&bytes)
            .unwrap()
            .map(|m| m.unwrap())
            .collect();
        assert_eq!(msgs.len(), 201);
        let twists: Vec<u64> = msgs
            .iter()
            .filter(|m| m.channel.topic == "/cmd_vel")
            .map(|m| m.log_time)
            .collect();
        assert_eq!(twists, (0..100).collect::<Vec<_>>());
        assert_eq!(&msgs[0].data[..4], &[0, 1, 0, 0], "CDR little endian");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn read_gives_messages_metadata_and_types_back_and_names_a_torn_end() {
        let dir = std::env::temp_dir().join(format!("ros2-bag-read-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("t.mcap");
        let mut w = BagWriter::create(&path, "test", 1024).unwrap();
        let a = w.channel::<Twist>("/cmd_vel").unwrap();
        let c = w.channel::<Int32>("/status").unwrap();
        w.metadata("params", BTreeMap::from([("k".into(), "1.5".into())]))
            .unwrap();
        for k in 0..200u64 {
            w.message(a, k, &Twist::planar(k as f64, -1.0)).unwrap();
            w.message(c, k, &Int32 { data: k as i32 }).unwrap();
        }
        w.finish().unwrap();
        let rec = read(&path).unwrap();
        assert_eq!(rec.truncated, None);
        assert_eq!(rec.messages.len(), 400);
        assert_eq!(rec.metadata["params"]["k"], "1.5");
        let m = &rec.messages[2];
        assert_eq!((m.topic.as_str(), m.log_ns), ("/cmd_vel", 1));
        assert_eq!(m.decode::<Twist>().unwrap(), Twist::planar(1.0, -1.0));
        assert!(
            m.decode::<Int32>()
                .unwrap_err()
                .contains("not a std_msgs/msg/Int32")
        );
        // Cut in the middle of the file, as a killed writer leaves it.
        let bytes = std::fs::read(&path).unwrap();
        let torn = dir.join("torn.mcap");
        std::fs::write(&torn, &bytes[..bytes.len() / 2]).unwrap();
        let rec = read(&torn).unwrap();
        assert!(rec.truncated.is_some());
        let n = rec.messages.len();
        assert!((100..400).contains(&n), "{n} messages before the tear");
        for (k, m) in rec.messages.iter().enumerate() {
            assert_eq!(
                m.log_ns,
                k as u64 / 2,
                "in order, none lost before the tear"
            );
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

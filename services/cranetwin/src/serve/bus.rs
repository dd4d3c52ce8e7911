//! The Zenoh side of the service: telemetry and run events out (one task
//! owns the publishers), live motion feeds in (a subscriber per twin bound
//! to a feed), and a queryable per twin answering its status. Key layout:
//! `cranetwin_api::bus` and docs/api.md.
//!
//! The session opens in the background ([`Bus::start`]): a service whose
//! router is not up yet (client mode, `connect.timeout_ms: -1`) still
//! answers REST and steps its twins. Until the session is open, twins are
//! declared when it opens and telemetry is dropped, as Zenoh itself drops
//! it when nobody is connected.

use std::collections::HashMap;
use std::path::Path;
use std::sync::{Arc, Mutex, OnceLock};

use cranetwin_api::bus;
use cranetwin_api::rest::MotionSource;
use tokio::sync::mpsc;
use zenoh::bytes::Encoding;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::query::Queryable;
use zenoh::{Session, Wait};

use super::registry::{keys, TwinEntry};

/// A message for the publisher task.
#[derive(Debug)]
pub enum BusMsg {
    Put {
        key: Arc<str>,
        payload: Arc<str>,
    },
    /// Many puts at once: the workers collect their telemetry for a few
    /// milliseconds and send it together, so the publisher task wakes at
    /// that rate instead of once per message.
    Batch(Vec<(Arc<str>, Arc<str>)>),
}

/// Sends to the publisher task; never blocks (called from the workers).
#[derive(Clone, Debug)]
pub struct BusHandle {
    tx: mpsc::UnboundedSender<BusMsg>,
}

impl BusHandle {
    pub fn send(&self, msg: BusMsg) {
        // Closed only at shutdown, when telemetry no longer matters.
        let _ = self.tx.send(msg);
    }
}

/// What a twin has declared on the bus; dropping it undeclares.
struct Declared {
    _status: Queryable<()>,
    _feed: Option<Subscriber<()>>,
}

pub struct Bus {
    /// Set once, when the session opens.
    session: OnceLock<Session>,
    declared: Mutex<HashMap<String, Declared>>,
    /// Twins attached before the session opened, with the motion source
    /// to subscribe: declared when it opens. Its lock also orders the
    /// session's opening against attaches and detaches.
    waiting: Mutex<HashMap<String, (Arc<TwinEntry>, MotionSource)>>,
}

/// How the opening of the session ended: `Err` ends the service; `Ok`
/// lists the ids of the twins attached before it that the bus then
/// refused (they are faulted in memory, with the reason; the service
/// stores that).
pub type Opened = tokio::sync::oneshot::Receiver<Result<Vec<String>, String>>;

/// The session configuration: a file (`--zenoh-config`, `ZENOH_CONFIG`)
/// or the embedded default (peer on `tcp/127.0.0.1:7447`, no scouting).
pub fn config(path: Option<&Path>) -> Result<zenoh::Config, String> {
    match path {
        Some(p) => zenoh::Config::from_file(p).map_err(|e| format!("{}: {e}", p.display())),
        None => {
            let json = bus::peer_config(&[bus::DEFAULT_LISTEN.to_string()], &[]).to_string();
            zenoh::Config::from_json5(&json).map_err(|e| e.to_string())
        }
    }
}

impl Bus {
    /// Starts opening the session in the background: the bus takes
    /// attaches and messages at once, and `Opened` says how the opening
    /// ended. Twins attached meanwhile are declared when it opens; one
    /// the bus refuses then comes up faulted with the reason.
    pub fn start(config: zenoh::Config) -> (Arc<Bus>, BusHandle, Opened) {
        let bus = Arc::new(Bus {
            session: OnceLock::new(),
            declared: Mutex::new(HashMap::new()),
            waiting: Mutex::new(HashMap::new()),
        });
        let (tx, mut rx) = mpsc::unbounded_channel();
        let (done, opened) = tokio::sync::oneshot::channel();
        let opening = bus.clone();
        tokio::spawn(async move {
            let open = std::future::IntoFuture::into_future(zenoh::open(config));
            let mut open = std::pin::pin!(open);
            let result = loop {
                tokio::select! {
                    r = &mut open => break r,
                    // Not connected yet: what the workers send is dropped,
                    // not kept (a router may be down for hours).
                    msg = rx.recv() => if msg.is_none() { return },
                }
            };
            match result {
                Ok(session) => {
                    let refused = opening.opened(session.clone());
                    let _ = done.send(Ok(refused));
                    publisher_task(session, rx).await;
                }
                Err(e) => {
                    let _ = done.send(Err(format!("zenoh: {e}")));
                }
            }
        });
        (bus, BusHandle { tx }, opened)
    }

    /// Whether the session is open.
    pub fn is_open(&self) -> bool {
        self.session.get().is_some()
    }

    /// The session is open: declare what waited for it. A twin it refuses
    /// (a feed key stored by an older version) is faulted with the reason,
    /// as at start-up; it cannot be running (a Zenoh feed has sent nothing
    /// before the session opened).
    fn opened(&self, session: Session) -> Vec<String> {
        let mut waiting = lock(&self.waiting);
        let _ = self.session.set(session);
        let mut refused = Vec::new();
        for (id, (twin, motion)) in waiting.drain() {
            if let Err(e) = self.declare(&twin, &motion) {
                let reason = format!("feed: cannot subscribe: {e}");
                eprintln!("cranetwin: twin {id}: {reason}");
                let mut i = twin.lock();
                i.state = cranetwin_api::rest::TwinState::Faulted;
                i.fault_reason = Some(reason);
                refused.push(id);
            }
        }
        refused
    }

    /// Declares a twin's queryable and, for a Zenoh feed, its subscriber
    /// (replacing what it had).
    pub fn attach(&self, twin: &Arc<TwinEntry>) -> Result<(), String> {
        let motion = twin.lock().spec.motion.clone();
        self.attach_for(twin, &motion)
    }

    /// Declares the twin's queryable and, for a Zenoh feed, the subscriber
    /// of `motion` (which the twin may not hold yet: an update subscribes
    /// before it commits, so that a key the bus refuses changes nothing).
    /// Replaces what was declared for the twin only when both succeed.
    /// Before the session opens, the twin and `motion` are remembered and
    /// declared when it does.
    pub fn attach_for(&self, twin: &Arc<TwinEntry>, motion: &MotionSource) -> Result<(), String> {
        let mut waiting = lock(&self.waiting);
        if self.session.get().is_none() {
            waiting.insert(twin.id.clone(), (twin.clone(), motion.clone()));
            return Ok(());
        }
        drop(waiting);
        self.declare(twin, motion)
    }

    fn declare(&self, twin: &Arc<TwinEntry>, motion: &MotionSource) -> Result<(), String> {
        let Some(session) = self.session.get() else {
            return Err("the zenoh session is not open".into());
        };
        // The twin's keys, as its document lists them.
        let keys = keys(&twin.vessel, &twin.id, motion);
        let status_key = keys.status;
        let answering = twin.clone();
        // Replies carry the twin's own key, so that a query on a wildcard
        // (`cranetwin/<vessel>/*/status`) tells the twins apart.
        let reply_key = status_key.clone();
        let status = session
            .declare_queryable(status_key)
            .callback(move |query| {
                let doc = serde_json::to_vec(&answering.document()).unwrap_or_default();
                let _ = query
                    .reply(reply_key.as_str(), doc)
                    .encoding(Encoding::APPLICATION_JSON)
                    .wait();
            })
            .wait()
            .map_err(|e| format!("zenoh queryable: {e}"))?;
        let feed = match keys.feed {
            Some(key) => {
                let feeding = twin.clone();
                Some(
                    session
                        .declare_subscriber(key)
                        .callback(move |sample| {
                            let bytes = sample.payload().to_bytes();
                            // A timestamped put is timed by its sender's
                            // clock; otherwise by its arrival here.
                            let sent = sample
                                .timestamp()
                                .and_then(|ts| {
                                    ts.get_time()
                                        .to_system_time()
                                        .duration_since(std::time::UNIX_EPOCH)
                                        .ok()
                                })
                                .map(|d| d.as_secs_f64());
                            feeding.accept_message(
                                &bytes,
                                sent.unwrap_or_else(unix_now_s),
                                None,
                                |_| {},
                            );
                        })
                        .wait()
                        .map_err(|e| format!("zenoh subscriber: {e}"))?,
                )
            }
            None => None,
        };
        lock(&self.declared).insert(
            twin.id.clone(),
            Declared {
                _status: status,
                _feed: feed,
            },
        );
        Ok(())
    }

    /// Undeclares a twin's queryable and subscriber.
    pub fn detach(&self, twin_id: &str) {
        lock(&self.waiting).remove(twin_id);
        lock(&self.declared).remove(twin_id);
    }

    pub async fn close(&self) {
        lock(&self.waiting).clear();
        lock(&self.declared).clear();
        if let Some(session) = self.session.get() {
            let _ = session.close().await;
        }
    }
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// One put on the key's publisher, declared on first use.
async fn put(
    session: &Session,
    publishers: &mut HashMap<Arc<str>, Publisher<'static>>,
    key: Arc<str>,
    payload: Arc<str>,
) {
    if !publishers.contains_key(&key) {
        // Every message the service publishes is one JSON object.
        match session
            .declare_publisher(key.to_string())
            .encoding(Encoding::APPLICATION_JSON)
            .await
        {
            Ok(p) => {
                publishers.insert(key.clone(), p);
            }
            Err(e) => {
                eprintln!("cranetwin: zenoh publisher {key}: {e}");
                return;
            }
        }
    }
    if let Some(p) = publishers.get(&key) {
        let _ = p.put(payload.as_bytes().to_vec()).await;
    }
    // Keys of deleted twins: keep the map bounded.
    if publishers.len() > 20_000 {
        publishers.clear();
    }
}

/// Publishes what the workers send, one publisher per key, declared once.
async fn publisher_task(session: Session, mut rx: mpsc::UnboundedReceiver<BusMsg>) {
    let mut publishers: HashMap<Arc<str>, Publisher<'static>> = HashMap::new();
    while let Some(msg) = rx.recv().await {
        match msg {
            BusMsg::Put { key, payload } => {
                put(&session, &mut publishers, key, payload).await;
            }
            BusMsg::Batch(items) => {
                for (key, payload) in items {
                    put(&session, &mut publishers, key, payload).await;
                }
            }
        }
    }
}

/// The service's clock, s since the Unix epoch: the arrival time given to
/// feed samples that carry no timestamp.
pub fn unix_now_s() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

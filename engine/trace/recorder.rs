//! [`TraceRecorder`]: a `tracing` subscriber that keeps every closed span as a complete
//! event of its thread and every GPU pass event on its device's track, and writes them as a
//! Chrome trace.
//!
//! Invariants: a span's event covers one enter-to-exit on one thread (a span entered twice
//! gives two events); times are nanoseconds since [`super::epoch`], the clock GPU pass
//! events are placed on, so both kinds share one time line exactly. Spans still open when
//! the trace is taken are left out (only what finished is shown).

use std::collections::{BTreeMap, HashMap};
use std::fmt;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, OnceLock};
use std::time::Instant;

use serde_json::{json, Map, Value};
use tracing::field::{Field, Visit};
use tracing::span::{Attributes, Id, Record};
use tracing::{Event, Level, Metadata, Subscriber};

use super::{since_epoch_ns, GPU_TARGET};
use crate::atomic::WriteError;

/// The trace file could not be written; nothing was written to its path.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum TraceError {
    /// Writing the file failed.
    #[error("--trace {0}")]
    Write(#[from] WriteError),
}

/// The track an event lies on.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Track {
    /// A host thread, by the recorder's number for it (its name: [`TraceRecorder::threads`]).
    Thread(u64),
    /// A GPU, by device name.
    Gpu(String),
}

/// One complete event: a span's enter to exit on a thread, or a pass on a GPU.
#[derive(Clone, Debug, PartialEq)]
pub struct TraceEvent {
    /// The span's `label` field when it has one, else its name; a GPU pass's name
    /// (`forward`, `readback`).
    pub name: String,
    /// Where it ran.
    pub track: Track,
    /// Start, in nanoseconds since [`super::epoch`].
    pub start_ns: u64,
    /// Duration in nanoseconds.
    pub dur_ns: u64,
    /// The span's fields (a GPU pass: `submission`, `clock`).
    pub args: Map<String, Value>,
}

/// A span's name and fields, kept while the span is alive.
struct SpanData {
    name: String,
    args: Map<String, Value>,
    refs: usize,
}

#[derive(Default)]
struct State {
    spans: HashMap<u64, SpanData>,
    /// Per thread: the spans entered and not exited yet, with their enter times.
    stacks: HashMap<u64, Vec<(u64, u64)>>,
    threads: BTreeMap<u64, String>,
    events: Vec<TraceEvent>,
}

/// ambit's trace subscriber: install it ([`TraceRecorder::install_global`] for the whole
/// process, as `ambit --trace` does, or [`TraceRecorder::scoped`] for the current thread),
/// do the work, then take the events ([`TraceRecorder::events`]) or write the file
/// ([`TraceRecorder::write`]). Cheap to clone (one shared recording).
///
/// ```
/// use ambit::trace::{TraceRecorder, Track};
///
/// let trace = TraceRecorder::new("example");
/// {
///     let _on = trace.scoped();
///     let _p = ambit::timings::phase("load scene");
/// }
/// let events = trace.events();
/// assert_eq!(events[0].name, "load scene");
/// assert!(matches!(events[0].track, Track::Thread(_)));
/// let json = trace.to_json();
/// assert!(json["traceEvents"].is_array());
/// ```
#[derive(Clone)]
pub struct TraceRecorder {
    process: Arc<str>,
    state: Arc<Mutex<State>>,
    next_span: Arc<AtomicU64>,
}

fn thread_number() -> u64 {
    static NEXT: AtomicU64 = AtomicU64::new(1);
    thread_local! {
        static NUMBER: u64 = NEXT.fetch_add(1, Ordering::Relaxed);
    }
    NUMBER.with(|n| *n)
}

impl TraceRecorder {
    /// An empty recording for a process named `process` in the trace (`ambit render`).
    pub fn new(process: &str) -> TraceRecorder {
        super::epoch();
        TraceRecorder {
            process: process.into(),
            state: Arc::default(),
            next_span: Arc::new(AtomicU64::new(1)),
        }
    }

    /// Makes this recorder the subscriber of every thread for the rest of the process;
    /// `false` when another global subscriber was set first (then nothing is recorded).
    pub fn install_global(&self) -> bool {
        tracing::subscriber::set_global_default(self.clone()).is_ok()
    }

    /// Makes this recorder the current thread's subscriber until the guard is dropped.
    ///
    /// Other threads may reach ambit's callsites for the first time while this recorder
    /// listens. With a single dispatcher registered, `tracing` asks only the registering
    /// thread's own dispatcher (none there) and caches "never" for every thread; a second,
    /// silent dispatcher kept for the process makes it ask every registered one instead, and
    /// this recorder answers "ask me each time".
    pub fn scoped(&self) -> tracing::subscriber::DefaultGuard {
        static SILENT: OnceLock<tracing::Dispatch> = OnceLock::new();
        SILENT.get_or_init(|| tracing::Dispatch::new(tracing::subscriber::NoSubscriber::new()));
        tracing::subscriber::set_default(self.clone())
    }

    fn state(&self) -> MutexGuard<'_, State> {
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// The events recorded so far, in the order they ended.
    pub fn events(&self) -> Vec<TraceEvent> {
        self.state().events.clone()
    }

    /// The threads seen so far: the recorder's number for each and its name (`main`,
    /// the thread's own name, or `thread N`).
    pub fn threads(&self) -> BTreeMap<u64, String> {
        self.state().threads.clone()
    }

    /// The trace as Chrome trace event JSON (`{"traceEvents": [...]}`): metadata events
    /// naming the process, each thread and each GPU track, then one complete (`X`) event
    /// per [`TraceEvent`], times in microseconds.
    pub fn to_json(&self) -> Value {
        let state = self.state();
        let pid = std::process::id();
        let mut gpus: BTreeMap<&str, u64> = BTreeMap::new();
        for e in &state.events {
            if let Track::Gpu(device) = &e.track {
                let n = gpus.len() as u64;
                gpus.entry(device).or_insert(GPU_TRACK_BASE + n);
            }
        }
        let meta = |name: &str, tid: u64, args: Value| json!({"name": name, "ph": "M", "pid": pid, "tid": tid, "args": args});
        let mut out = vec![meta("process_name", 0, json!({"name": &*self.process}))];
        for (index, (tid, name)) in state.threads.iter().enumerate() {
            out.push(meta("thread_name", *tid, json!({ "name": name })));
            out.push(meta(
                "thread_sort_index",
                *tid,
                json!({ "sort_index": index }),
            ));
        }
        for (index, (device, tid)) in gpus.iter().enumerate() {
            out.push(meta(
                "thread_name",
                *tid,
                json!({ "name": format!("GPU: {device}") }),
            ));
            let sort = state.threads.len() + index;
            out.push(meta(
                "thread_sort_index",
                *tid,
                json!({ "sort_index": sort }),
            ));
        }
        for e in &state.events {
            let (tid, cat) = match &e.track {
                Track::Thread(t) => (*t, "cpu"),
                Track::Gpu(device) => (gpus[device.as_str()], "gpu"),
            };
            out.push(json!({
                "name": e.name,
                "cat": cat,
                "ph": "X",
                "pid": pid,
                "tid": tid,
                "ts": e.start_ns as f64 / 1e3,
                "dur": e.dur_ns as f64 / 1e3,
                "args": e.args,
            }));
        }
        json!({"traceEvents": out, "displayTimeUnit": "ms"})
    }

    /// Writes the trace to `path` (atomically: the old file or the whole new one).
    pub fn write(&self, path: &Path) -> Result<(), TraceError> {
        let json = self.to_json();
        let _t = crate::timings::phase("write trace");
        let text = serde_json::to_vec(&json).expect("a JSON value serialises");
        Ok(crate::atomic::write(path, &text)?)
    }

    /// The current thread's number, naming it on first sight.
    fn this_thread(state: &mut State) -> u64 {
        let tid = thread_number();
        state.threads.entry(tid).or_insert_with(|| {
            let t = std::thread::current();
            match t.name() {
                Some(name) => name.to_string(),
                None => format!("thread {tid}"),
            }
        });
        tid
    }
}

/// Where GPU tracks are numbered from (above any thread's number).
const GPU_TRACK_BASE: u64 = 1 << 32;

/// Collects fields into JSON.
struct Fields<'a>(&'a mut Map<String, Value>);

impl Visit for Fields<'_> {
    fn record_debug(&mut self, field: &Field, value: &dyn fmt::Debug) {
        self.0
            .insert(field.name().into(), Value::String(format!("{value:?}")));
    }
    fn record_str(&mut self, field: &Field, value: &str) {
        self.0
            .insert(field.name().into(), Value::String(value.into()));
    }
    fn record_u64(&mut self, field: &Field, value: u64) {
        self.0.insert(field.name().into(), value.into());
    }
    fn record_i64(&mut self, field: &Field, value: i64) {
        self.0.insert(field.name().into(), value.into());
    }
    fn record_f64(&mut self, field: &Field, value: f64) {
        self.0.insert(field.name().into(), json!(value));
    }
    fn record_bool(&mut self, field: &Field, value: bool) {
        self.0.insert(field.name().into(), value.into());
    }
}

/// A GPU pass event's fields, when all are there.
fn gpu_event(args: &Map<String, Value>) -> Option<TraceEvent> {
    let device = args.get("device")?.as_str()?;
    let pass = args.get("pass")?.as_str()?;
    let start = args.get("start_ns")?.as_u64()?;
    let end = args.get("end_ns")?.as_u64()?;
    let mut rest = args.clone();
    for k in ["device", "pass", "start_ns", "end_ns", "message"] {
        rest.remove(k);
    }
    Some(TraceEvent {
        name: pass.to_string(),
        track: Track::Gpu(device.to_string()),
        start_ns: start,
        dur_ns: end.saturating_sub(start),
        args: rest,
    })
}

impl Subscriber for TraceRecorder {
    fn register_callsite(&self, metadata: &'static Metadata<'static>) -> tracing_core::Interest {
        // "Ask me each time" rather than a cached yes: scoped recorders listen on their own
        // thread only, while other threads (tests) reach the same callsites.
        if self.enabled(metadata) {
            tracing_core::Interest::sometimes()
        } else {
            tracing_core::Interest::never()
        }
    }

    fn enabled(&self, metadata: &Metadata<'_>) -> bool {
        if metadata.is_span() {
            *metadata.level() <= Level::DEBUG
        } else {
            metadata.target() == GPU_TARGET
        }
    }

    fn new_span(&self, span: &Attributes<'_>) -> Id {
        let mut args = Map::new();
        span.record(&mut Fields(&mut args));
        let name = match args.remove("label") {
            Some(Value::String(label)) => label,
            _ => span.metadata().name().to_string(),
        };
        let id = self.next_span.fetch_add(1, Ordering::Relaxed);
        self.state().spans.insert(
            id,
            SpanData {
                name,
                args,
                refs: 1,
            },
        );
        Id::from_u64(id)
    }

    fn record(&self, span: &Id, values: &Record<'_>) {
        if let Some(data) = self.state().spans.get_mut(&span.into_u64()) {
            values.record(&mut Fields(&mut data.args));
        }
    }

    fn record_follows_from(&self, _span: &Id, _follows: &Id) {}

    fn event(&self, event: &Event<'_>) {
        let mut args = Map::new();
        event.record(&mut Fields(&mut args));
        if let Some(e) = gpu_event(&args) {
            self.state().events.push(e);
        }
    }

    fn enter(&self, span: &Id) {
        let now = since_epoch_ns(Instant::now());
        let mut state = self.state();
        let tid = Self::this_thread(&mut state);
        state
            .stacks
            .entry(tid)
            .or_default()
            .push((span.into_u64(), now));
    }

    fn exit(&self, span: &Id) {
        let now = since_epoch_ns(Instant::now());
        let mut state = self.state();
        let tid = Self::this_thread(&mut state);
        let id = span.into_u64();
        let Some(stack) = state.stacks.get_mut(&tid) else {
            return;
        };
        let Some(at) = stack.iter().rposition(|(s, _)| *s == id) else {
            return;
        };
        let (_, start) = stack.remove(at);
        let Some(data) = state.spans.get(&id) else {
            return;
        };
        let event = TraceEvent {
            name: data.name.clone(),
            track: Track::Thread(tid),
            start_ns: start,
            dur_ns: now.saturating_sub(start),
            args: data.args.clone(),
        };
        state.events.push(event);
    }

    fn clone_span(&self, id: &Id) -> Id {
        if let Some(data) = self.state().spans.get_mut(&id.into_u64()) {
            data.refs += 1;
        }
        id.clone()
    }

    fn try_close(&self, id: Id) -> bool {
        let mut state = self.state();
        let key = id.into_u64();
        let Some(data) = state.spans.get_mut(&key) else {
            return false;
        };
        data.refs -= 1;
        if data.refs == 0 {
            state.spans.remove(&key);
            true
        } else {
            false
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spans_nest_per_thread_and_gpu_events_get_their_own_track() {
        let trace = TraceRecorder::new("test");
        let t0 = Instant::now();
        {
            let _on = trace.scoped();
            let outer = crate::timings::phase("outer");
            {
                let _inner = crate::timings::phase("inner");
            }
            drop(outer);
            super::super::gpu_pass(
                "dev",
                "forward",
                7,
                (t0, Instant::now()),
                super::super::GpuClock::Fence,
                250,
            );
        }
        let events = trace.events();
        let names: Vec<&str> = events.iter().map(|e| e.name.as_str()).collect();
        assert_eq!(names, ["inner", "outer", "forward"]);
        let (inner, outer, gpu) = (&events[0], &events[1], &events[2]);
        assert!(outer.start_ns <= inner.start_ns);
        assert!(inner.start_ns + inner.dur_ns <= outer.start_ns + outer.dur_ns);
        assert_eq!(inner.track, outer.track);
        assert_eq!(gpu.track, Track::Gpu("dev".into()));
        assert_eq!(gpu.args["submission"], 7);
        assert_eq!(gpu.args["clock"], "fence");
        assert_eq!(gpu.args["uncertainty_ns"], 250);
        let json = trace.to_json();
        let all = json["traceEvents"].as_array().unwrap();
        let gpu_name = all
            .iter()
            .find(|e| e["ph"] == "M" && e["args"]["name"] == "GPU: dev")
            .expect("the GPU track is named");
        let gpu_x = all.iter().find(|e| e["name"] == "forward").unwrap();
        assert_eq!(gpu_x["tid"], gpu_name["tid"]);
        assert_ne!(
            gpu_x["tid"],
            all.iter().find(|e| e["name"] == "inner").unwrap()["tid"]
        );
        assert!(all
            .iter()
            .any(|e| e["name"] == "process_name" && e["args"]["name"] == "test"));
    }

    #[test]
    fn nothing_is_recorded_outside_the_scope() {
        let trace = TraceRecorder::new("test");
        {
            let _p = crate::timings::phase("unseen");
        }
        assert!(trace.events().is_empty());
    }
}

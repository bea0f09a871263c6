//! Timing benchmarks on the machine's two cores (a harness, not criterion: it needs two
//! processes and absolute clocks). Nothing here asserts a time.
//!
//! `cargo bench --bench timing` (about 8 min; `-- --quick` for about 2 min; `--transport-only`
//! for the transport tables alone, `--transports iox2-events,pipe` for some of their rows) writes
//! `target/bench-report/timing.md` with the tables, .hgrm files and PNG plots:
//! - transport: state/torque round trip between two processes, flat out and paced at 1 kHz,
//!   armhil over iceoryx2 (event wake-ups, busy-poll), UDP on 127.0.0.1, a Unix datagram
//!   socket, and the floors (pipe ping-pong, shared-memory spin); cores 0/1 and same core;
//! - loop jitter: wake-up lateness at 1 kHz, plain sleep and sleep-then-spin, SCHED_OTHER and
//!   SCHED_FIFO, beside a cyclictest-style baseline (same interval, same core, same run);
//! - end to end: 60 s realtime `armhil run` idle and with a CPU hog on core 1;
//! - the live view's cost: realtime runs without `--live`, with a reading and with a stalled
//!   Foxglove client;
//! - lockstep throughput: each setting and `armhil sim` (the ceiling) take turns in 3 rounds
//!   (2 with `--quick`, `--lockstep-rounds R`; `--lockstep-only` for this table alone), each
//!   setting's ratio to the ceiling taken within its round.
//!
//! Internal: the same binary re-runs itself as the echo side (`--role pong ...`).

use std::io::{Read, Write};
use std::net::UdpSocket;
use std::os::unix::net::UnixDatagram;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// The tests' domain cleanup (test-only code: it removes a domain this program owns).
#[path = "../tests/common/domain.rs"]
mod domain;

#[path = "common/help.rs"]
mod help;
#[path = "common/order.rs"]
mod order;
use armhil::timing::{self, monotonic_ns, LatencyHistogram, RtOptions, TickWait};
use armhil::transport::{futex, ControllerEndpoint, PlantEndpoint, Waiting, Wakeup};
use armhil::wire::{plant_flags, StateSample, TorqueSample};

/// The socket and pipe rows move the wire's own sizes (296 and 168 bytes).
const STATE_BYTES: usize = std::mem::size_of::<StateSample>();
const TORQUE_BYTES: usize = std::mem::size_of::<TorqueSample>();
const STOP: u8 = 0xFF;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Transport {
    Iceoryx2Events,
    Iceoryx2StockEvents,
    Iceoryx2BusyPoll,
    Udp,
    UnixDatagram,
    Pipe,
    Futex,
    ShmSpin,
}

impl Transport {
    const ALL: [Transport; 8] = [
        Transport::Iceoryx2Events,
        Transport::Iceoryx2StockEvents,
        Transport::Iceoryx2BusyPoll,
        Transport::Udp,
        Transport::UnixDatagram,
        Transport::Pipe,
        Transport::Futex,
        Transport::ShmSpin,
    ];

    fn name(self) -> &'static str {
        match self {
            Transport::Iceoryx2Events => "armhil iceoryx2, futex events (armhil's peers)",
            Transport::Iceoryx2StockEvents => "armhil iceoryx2, stock ipc events (raw peers)",
            Transport::Iceoryx2BusyPoll => "armhil iceoryx2 busy-poll",
            Transport::Udp => "UDP 127.0.0.1",
            Transport::UnixDatagram => "Unix datagram",
            Transport::Pipe => "pipe ping-pong (floor, blocking)",
            Transport::Futex => "futex ping-pong in shared memory (floor, blocking)",
            Transport::ShmSpin => "shared-memory spin (floor, polling)",
        }
    }

    fn tag(self) -> &'static str {
        match self {
            Transport::Iceoryx2Events => "iox2-events",
            Transport::Iceoryx2StockEvents => "iox2-stock",
            Transport::Iceoryx2BusyPoll => "iox2-busy",
            Transport::Udp => "udp",
            Transport::UnixDatagram => "unix",
            Transport::Pipe => "pipe",
            Transport::Futex => "futex",
            Transport::ShmSpin => "shm",
        }
    }

    /// The iceoryx2 rows, with the controller side's wake-up services.
    fn iceoryx2(self) -> Option<Wakeup> {
        match self {
            Transport::Iceoryx2Events | Transport::Iceoryx2BusyPoll => Some(Wakeup::Futex),
            Transport::Iceoryx2StockEvents => Some(Wakeup::Stock),
            _ => None,
        }
    }

    fn from_tag(tag: &str) -> Transport {
        *Transport::ALL
            .iter()
            .find(|t| t.tag() == tag)
            .expect("known transport")
    }

    fn spins(self) -> bool {
        matches!(self, Transport::Iceoryx2BusyPoll | Transport::ShmSpin)
    }

    /// How an iceoryx2 side of this row waits.
    fn waiting(self) -> Waiting {
        if self.spins() {
            Waiting::Spin
        } else {
            Waiting::Sleep
        }
    }
}

fn pin(cpu: usize) {
    let _ = timing::apply_rt(&RtOptions {
        cpu: Some(cpu),
        ..Default::default()
    });
}

/// Gives this thread every online CPU and SCHED_OTHER back, as a user's shell has them. The
/// transport and jitter rows pinned it to core 0, and a command started from it inherits
/// that: the plant's recorder thread, which chooses no CPU of its own, would share core 0
/// with the plant (and, in lockstep, with the controller).
fn unpin() {
    // SAFETY: a zeroed cpu_set_t is the empty set; CPU_SET and sched_setaffinity only write
    // it or read it. Online CPUs, not `available_parallelism` (which reads the current mask).
    unsafe {
        let mut all: libc::cpu_set_t = std::mem::zeroed();
        for cpu in 0..libc::sysconf(libc::_SC_NPROCESSORS_ONLN).max(1) as usize {
            libc::CPU_SET(cpu, &mut all);
        }
        libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &all);
    }
    let _ = timing::leave_fifo();
}

/// Both sides of one exchange, behind a common shape: `ping` sends a state and waits for the
/// answer; `pong` answers until it receives the stop message.
trait Side {
    fn ping(&mut self, seq: u64);
    fn stop(&mut self);
    fn pong(&mut self) -> bool;
}

struct Iox2Ping(PlantEndpoint, Waiting);
struct Iox2Pong(ControllerEndpoint, Waiting, Option<u64>);

impl Side for Iox2Ping {
    fn ping(&mut self, seq: u64) {
        let s = StateSample::new(seq, 0.0, &[0.0; 6], &[0.0; 6], plant_flags::RUNNING);
        let published = self.0.publish_state(s).unwrap();
        let w = self.0.wait_torque(seq, published + 1_000_000_000, self.1);
        // After Ctrl-C the wait returns at once; the row is then dropped.
        assert!(
            w.sample.is_some() || timing::stop_requested(),
            "no answer in 1 s"
        );
    }
    fn stop(&mut self) {
        let s = StateSample::new(u64::MAX, 0.0, &[0.0; 6], &[0.0; 6], plant_flags::STOPPING);
        let _ = self.0.publish_state(s);
    }
    fn pong(&mut self) -> bool {
        unreachable!()
    }
}

impl Side for Iox2Pong {
    fn ping(&mut self, _: u64) {
        unreachable!()
    }
    fn stop(&mut self) {}
    fn pong(&mut self) -> bool {
        let wait = self
            .0
            .wait_state(self.2, monotonic_ns() + 10_000_000_000, self.1);
        let Some((s, _)) = wait.sample else {
            return false;
        };
        if s.flags & plant_flags::STOPPING != 0 {
            return false;
        }
        self.2 = Some(s.seq);
        let t = TorqueSample::answer(s.seq, &[0.0; 6], 0);
        self.0.publish_torque(t).unwrap();
        true
    }
}

struct Udp(UdpSocket, std::net::SocketAddr);
struct Unix(UnixDatagram, PathBuf);
struct Pipe(std::fs::File, std::fs::File);
struct Shm(*mut u8);
/// Two futex words (ping's, pong's) in a shared mapping: a side stores the seq into its word,
/// wakes the other, and sleeps on the other's word until it holds the seq.
struct FutexFloor(*mut u8);

fn message(seq: u64, len: usize) -> [u8; STATE_BYTES] {
    let mut buf = [0u8; STATE_BYTES];
    buf[..8].copy_from_slice(&seq.to_le_bytes());
    buf[len - 1] = 1;
    buf
}

impl Side for Udp {
    fn ping(&mut self, seq: u64) {
        self.0.send_to(&message(seq, STATE_BYTES), self.1).unwrap();
        let mut buf = [0u8; STATE_BYTES];
        self.0.recv(&mut buf).unwrap();
    }
    fn stop(&mut self) {
        let _ = self.0.send_to(&[STOP; STATE_BYTES], self.1);
    }
    fn pong(&mut self) -> bool {
        let mut buf = [0u8; STATE_BYTES];
        let (n, from) = self.0.recv_from(&mut buf).unwrap();
        if n > 0 && buf.iter().all(|b| *b == STOP) {
            return false;
        }
        self.0.send_to(&buf[..TORQUE_BYTES], from).unwrap();
        true
    }
}

impl Side for Unix {
    fn ping(&mut self, seq: u64) {
        self.0.send_to(&message(seq, STATE_BYTES), &self.1).unwrap();
        let mut buf = [0u8; STATE_BYTES];
        self.0.recv(&mut buf).unwrap();
    }
    fn stop(&mut self) {
        let _ = self.0.send_to(&[STOP; STATE_BYTES], &self.1);
    }
    fn pong(&mut self) -> bool {
        let mut buf = [0u8; STATE_BYTES];
        let n = self.0.recv(&mut buf).unwrap();
        if n > 0 && buf.iter().all(|b| *b == STOP) {
            return false;
        }
        self.0.send_to(&buf[..TORQUE_BYTES], &self.1).unwrap();
        true
    }
}

impl Side for Pipe {
    fn ping(&mut self, seq: u64) {
        self.0.write_all(&message(seq, STATE_BYTES)).unwrap();
        let mut buf = [0u8; TORQUE_BYTES];
        self.1.read_exact(&mut buf).unwrap();
    }
    fn stop(&mut self) {
        let _ = self.0.write_all(&[STOP; STATE_BYTES]);
    }
    fn pong(&mut self) -> bool {
        let mut buf = [0u8; STATE_BYTES];
        if self.1.read_exact(&mut buf).is_err() || buf.iter().all(|b| *b == STOP) {
            return false;
        }
        self.0.write_all(&buf[..TORQUE_BYTES]).unwrap();
        true
    }
}

impl Shm {
    fn counters(&self) -> (&AtomicU64, &AtomicU64) {
        // SAFETY: the mapping is 4096 bytes, 64-byte aligned offsets, shared by both sides.
        unsafe {
            (
                &*(self.0 as *const AtomicU64),
                &*(self.0.add(64) as *const AtomicU64),
            )
        }
    }
}

impl Side for Shm {
    fn ping(&mut self, seq: u64) {
        let (ping, pong) = self.counters();
        ping.store(seq + 1, Ordering::Release);
        while pong.load(Ordering::Acquire) != seq + 1 {
            std::hint::spin_loop();
        }
    }
    fn stop(&mut self) {
        self.counters().0.store(u64::MAX, Ordering::Release);
    }
    fn pong(&mut self) -> bool {
        let (ping, pong) = self.counters();
        let last = pong.load(Ordering::Acquire);
        loop {
            let v = ping.load(Ordering::Acquire);
            if v == u64::MAX {
                return false;
            }
            if v != last {
                pong.store(v, Ordering::Release);
                return true;
            }
            std::hint::spin_loop();
        }
    }
}

impl FutexFloor {
    fn words(&self) -> (&std::sync::atomic::AtomicU32, &std::sync::atomic::AtomicU32) {
        // SAFETY: the mapping is 4096 bytes, 64-byte aligned offsets, shared by both sides.
        unsafe {
            (
                &*(self.0 as *const std::sync::atomic::AtomicU32),
                &*(self.0.add(64) as *const std::sync::atomic::AtomicU32),
            )
        }
    }
}

/// Sleeps until `word` leaves `seen`, returns its value.
fn futex_wait_change(word: &std::sync::atomic::AtomicU32, seen: u32) -> u32 {
    loop {
        let v = word.load(Ordering::Acquire);
        if v != seen {
            return v;
        }
        futex(word, libc::FUTEX_WAIT, seen, None);
    }
}

impl Side for FutexFloor {
    fn ping(&mut self, seq: u64) {
        let (ping, pong) = self.words();
        let before = pong.load(Ordering::Acquire);
        ping.store(seq as u32, Ordering::Release);
        futex(ping, libc::FUTEX_WAKE, 1, None);
        futex_wait_change(pong, before);
    }
    fn stop(&mut self) {
        let ping = self.words().0;
        ping.store(u32::MAX, Ordering::Release);
        futex(ping, libc::FUTEX_WAKE, 1, None);
    }
    fn pong(&mut self) -> bool {
        let (ping, pong) = self.words();
        let v = futex_wait_change(ping, pong.load(Ordering::Acquire));
        if v == u32::MAX {
            return false;
        }
        pong.store(v, Ordering::Release);
        futex(pong, libc::FUTEX_WAKE, 1, None);
        true
    }
}

fn shm_map(path: &Path) -> *mut u8 {
    let file = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(path)
        .unwrap();
    file.set_len(4096).unwrap();
    use std::os::fd::AsRawFd;
    // SAFETY: a fresh shared mapping of a 4096-byte file.
    let p = unsafe {
        libc::mmap(
            std::ptr::null_mut(),
            4096,
            libc::PROT_READ | libc::PROT_WRITE,
            libc::MAP_SHARED,
            file.as_raw_fd(),
            0,
        )
    };
    assert!(p != libc::MAP_FAILED);
    p as *mut u8
}

/// Where one transport row's rendezvous files live.
fn rendezvous(tag: &str) -> PathBuf {
    std::env::temp_dir().join(format!("armhil-bench-{}-{tag}", std::process::id()))
}

/// The harness's iceoryx2 domain, for its transport rows and for the `armhil run` commands
/// it starts (removed at the end: nothing is left in the default domain).
const DOMAIN: &str = "armhilbench_";

fn pong_main(transport: Transport, dir: &Path, cpu: usize) {
    pin(cpu);
    let mut side: Box<dyn Side> = match transport {
        Transport::Iceoryx2Events
        | Transport::Iceoryx2StockEvents
        | Transport::Iceoryx2BusyPoll => {
            let prefix = dir.file_name().unwrap().to_string_lossy().replace('.', "_");
            let wakeup = transport.iceoryx2().unwrap();
            Box::new(Iox2Pong(
                ControllerEndpoint::open_with(DOMAIN, &prefix, 0, Some(6), wakeup).unwrap(),
                transport.waiting(),
                None,
            ))
        }
        Transport::Udp => {
            let port: u16 = std::fs::read_to_string(dir.join("port"))
                .unwrap()
                .trim()
                .parse()
                .unwrap();
            let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
            let peer = std::net::SocketAddr::from(([127, 0, 0, 1], port));
            sock.send_to(b"hello", peer).unwrap();
            Box::new(Udp(sock, peer))
        }
        Transport::UnixDatagram => {
            let sock = UnixDatagram::bind(dir.join("pong.sock")).unwrap();
            sock.send_to(b"hello", dir.join("ping.sock")).unwrap();
            Box::new(Unix(sock, dir.join("ping.sock")))
        }
        Transport::Pipe => {
            // Same order as the ping side (a, then b), or the two opens deadlock.
            let from_ping = std::fs::File::open(dir.join("a")).unwrap();
            let to_ping = std::fs::OpenOptions::new()
                .write(true)
                .open(dir.join("b"))
                .unwrap();
            Box::new(Pipe(to_ping, from_ping))
        }
        Transport::ShmSpin => Box::new(Shm(shm_map(&dir.join("shm")))),
        Transport::Futex => Box::new(FutexFloor(shm_map(&dir.join("shm")))),
    };
    while side.pong() {}
}

fn spawn_pong(transport: Transport, dir: &Path, cpu: usize) -> Child {
    Command::new(std::env::current_exe().unwrap())
        .args(["--role", "pong", "--transport", transport.tag(), "--dir"])
        .arg(dir)
        .args(["--cpu", &cpu.to_string()])
        .stdout(Stdio::null())
        .spawn()
        .unwrap()
}

/// One transport row: round trips flat out or paced at 1 kHz, ping on core 0.
fn transport_row(
    transport: Transport,
    pong_cpu: usize,
    paced: bool,
    samples: usize,
) -> LatencyHistogram {
    let dir = rendezvous(&format!("{}-{}-{}", transport.tag(), pong_cpu, paced as u8));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    pin(0);
    let (mut side, child): (Box<dyn Side>, Child) = match transport {
        Transport::Iceoryx2Events
        | Transport::Iceoryx2StockEvents
        | Transport::Iceoryx2BusyPoll => {
            let prefix = dir.file_name().unwrap().to_string_lossy().replace('.', "_");
            let ping = PlantEndpoint::open(DOMAIN, &prefix, 0, 6).unwrap();
            let child = spawn_pong(transport, &dir, pong_cpu);
            let mut side = Iox2Ping(ping, transport.waiting());
            // Wait until the subscriber is there: answers come back.
            std::thread::sleep(Duration::from_millis(300));
            side.ping(0);
            (Box::new(side), child)
        }
        Transport::Udp => {
            let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
            std::fs::write(
                dir.join("port"),
                sock.local_addr().unwrap().port().to_string(),
            )
            .unwrap();
            let child = spawn_pong(transport, &dir, pong_cpu);
            let mut buf = [0u8; 16];
            let (_, peer) = sock.recv_from(&mut buf).unwrap();
            (Box::new(Udp(sock, peer)), child)
        }
        Transport::UnixDatagram => {
            let sock = UnixDatagram::bind(dir.join("ping.sock")).unwrap();
            let child = spawn_pong(transport, &dir, pong_cpu);
            let mut buf = [0u8; 16];
            sock.recv(&mut buf).unwrap();
            (Box::new(Unix(sock, dir.join("pong.sock"))), child)
        }
        Transport::Pipe => {
            for f in ["a", "b"] {
                let c = std::ffi::CString::new(dir.join(f).to_string_lossy().as_bytes()).unwrap();
                // SAFETY: creating a FIFO at a path we own.
                unsafe { libc::mkfifo(c.as_ptr(), 0o600) };
            }
            let child = spawn_pong(transport, &dir, pong_cpu);
            let to_pong = std::fs::OpenOptions::new()
                .write(true)
                .open(dir.join("a"))
                .unwrap();
            let from_pong = std::fs::File::open(dir.join("b")).unwrap();
            (Box::new(Pipe(to_pong, from_pong)), child)
        }
        Transport::ShmSpin => {
            let p = shm_map(&dir.join("shm"));
            let child = spawn_pong(transport, &dir, pong_cpu);
            (Box::new(Shm(p)), child)
        }
        Transport::Futex => {
            let p = shm_map(&dir.join("shm"));
            let child = spawn_pong(transport, &dir, pong_cpu);
            (Box::new(FutexFloor(p)), child)
        }
    };
    let mut h = LatencyHistogram::new(format!(
        "{} {} {}",
        transport.name(),
        if paced { "1 kHz" } else { "flat out" },
        if pong_cpu == 0 {
            "same core"
        } else {
            "cores 0/1"
        }
    ));
    for seq in 1..=50u64 {
        side.ping(seq); // warm-up
    }
    let start = monotonic_ns() + 1_000_000;
    for k in 0..samples as u64 {
        if paced {
            timing::sleep_until_ns(start + k * 1_000_000, &|| false);
        }
        let t0 = monotonic_ns();
        side.ping(100 + k);
        h.record_ns(monotonic_ns() - t0);
    }
    side.stop();
    let mut child = child;
    let _ = child.wait();
    drop(side);
    let _ = std::fs::remove_dir_all(&dir);
    h
}

/// The last line of timing.md while the harness still measures.
const IN_PROGRESS: &str = "\n*The run goes on: the sections above are complete.*\n";

/// Writes the report as far as it goes (so that Ctrl-C loses only the section in progress),
/// then stops the harness there if Ctrl-C came.
fn checkpoint(out: &Path, md: &str) {
    let _ = std::fs::write(out.join("timing.md"), format!("{md}{IN_PROGRESS}"));
    stop_if_asked(out);
}

/// After SIGINT or SIGTERM: marks timing.md as stopped, removes the harness's iceoryx2
/// domain and exits 130; the rows of a command that the signal cut short are not reported.
fn stop_if_asked(out: &Path) {
    if !timing::stop_requested() {
        return;
    }
    let signal = timing::stop_signal();
    let path = out.join("timing.md");
    let kept = match std::fs::read_to_string(&path) {
        Ok(text) => {
            let note = format!(
                "\n*Stopped by signal {signal}: the sections above are complete, the rest was not measured.*\n"
            );
            let _ = std::fs::write(&path, text.replace(IN_PROGRESS, &note));
            format!("{} holds the sections measured before it", path.display())
        }
        Err(_) => "no section was complete".into(),
    };
    domain::remove_domain(DOMAIN);
    eprintln!("timing: stopped by signal {signal}: {kept}");
    std::process::exit(130);
}

/// Wake-up lateness at 1 kHz on core 0.
fn jitter_row(
    name: &str,
    wait: TickWait,
    fifo: bool,
    phase_ns: u64,
    samples: usize,
) -> LatencyHistogram {
    let _guard = timing::apply_rt(&RtOptions {
        cpu: Some(0),
        fifo_priority: fifo.then_some(80),
        lock_memory: true,
        cpu_dma_latency_zero: true,
    });
    let mut h = LatencyHistogram::new(name);
    let start = (monotonic_ns() / 1_000_000 + 5) * 1_000_000 + phase_ns;
    for k in 0..samples as u64 {
        let deadline = start + k * 1_000_000;
        let woke = timing::wait_until(deadline, wait, &|| false);
        h.record_ns(woke.saturating_sub(deadline));
    }
    // Back to SCHED_OTHER for the next rows.
    let param = libc::sched_param { sched_priority: 0 };
    // SAFETY: plain syscall.
    unsafe { libc::sched_setscheduler(0, libc::SCHED_OTHER, &param) };
    h
}

fn row(h: &LatencyHistogram, floor: Option<&LatencyHistogram>) -> String {
    let ps = [50.0, 90.0, 99.0, 99.9];
    let mut cells: Vec<String> = ps
        .iter()
        .map(|p| format!("{:.1}", h.percentile_us(*p)))
        .collect();
    cells.push(format!("{:.1}", h.max_us()));
    let ratio = floor.map_or(String::from(""), |f| {
        format!(
            "{:.2} / {:.2}",
            h.percentile_us(50.0) / f.percentile_us(50.0),
            h.percentile_us(99.0) / f.percentile_us(99.0)
        )
    });
    format!(
        "| {} | {} | {} | {ratio} |",
        h.name,
        h.count(),
        cells.join(" | ")
    )
}

fn table(title: &str, rows: &[String], ratio_header: &str) -> String {
    format!(
        "### {title}\n\n| row | n | p50 µs | p90 µs | p99 µs | p99.9 µs | max µs | {ratio_header} |\n|---|---:|---:|---:|---:|---:|---:|---:|\n{}\n",
        rows.join("\n")
    )
}

fn write_hgrm(dir: &Path, h: &LatencyHistogram) {
    let name: String = h
        .name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    std::fs::write(dir.join(format!("{name}.hgrm")), h.to_hgrm()).unwrap();
}

fn armhil_bin(name: &str) -> PathBuf {
    std::env::current_exe()
        .unwrap()
        .parent()
        .unwrap()
        .parent()
        .unwrap()
        .join(name)
}

fn e2e(out: &Path, tag: &str, seconds: f64, hog: bool) -> serde_json::Value {
    e2e_with(out, tag, seconds, hog, &[])
}

fn e2e_with(out: &Path, tag: &str, seconds: f64, hog: bool, extra: &[&str]) -> serde_json::Value {
    let dir = out.join(format!("e2e-{tag}"));
    let _ = std::fs::remove_dir_all(&dir); // this report's own folder (a run never overwrites one)
    let mut hog_child = hog.then(|| {
        Command::new("taskset")
            .args(["-c", "1", "sh", "-c", "while :; do :; done"])
            .spawn()
            .expect("taskset (util-linux) starts the CPU hog")
    });
    let status = Command::new(armhil_bin("armhil"))
        .args([
            "run",
            "--domain",
            DOMAIN,
            "--prefix",
            &format!("bench-{tag}"),
            "--require",
            "0",
            "--duration",
            &seconds.to_string(),
        ])
        .args(extra)
        .arg("--out")
        .arg(&dir)
        .stdout(Stdio::null())
        .status()
        .expect("armhil run (cargo build --release first)");
    if let Some(h) = hog_child.as_mut() {
        let _ = h.kill();
        let _ = h.wait();
    }
    stop_if_asked(out);
    assert!(status.code().is_some(), "armhil run died");
    serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).unwrap()
}

/// Where the `--live` rows serve (loopback, this harness only).
const LIVE_ADDR: &str = "127.0.0.1:18765";

/// A Foxglove WebSocket client of `--live` on a thread: connects (retrying while the plant
/// starts), subscribes to every advertised channel, then reads every message (`reading`) or
/// never reads again. Returns the messages it read.
fn live_client(reading: bool) -> std::thread::JoinHandle<u64> {
    std::thread::spawn(move || {
        use tungstenite::client::IntoClientRequest;
        let started = Instant::now();
        let (mut ws, _) = loop {
            let mut request = format!("ws://{LIVE_ADDR}").into_client_request().unwrap();
            request
                .headers_mut()
                .insert("Sec-WebSocket-Protocol", "foxglove.sdk.v1".parse().unwrap());
            match tungstenite::connect(request) {
                Ok(c) => break c,
                Err(_) if started.elapsed() < Duration::from_secs(30) => {
                    std::thread::sleep(Duration::from_millis(20))
                }
                Err(e) => panic!("--live client: {e}"),
            }
        };
        let mut subscribed = 0;
        let mut received = 0u64;
        while let Ok(message) = ws.read() {
            match message {
                tungstenite::Message::Text(text) => {
                    let m: serde_json::Value = serde_json::from_str(&text).unwrap_or_default();
                    if m["op"] == "advertise" {
                        let subscriptions: Vec<_> = m["channels"]
                            .as_array()
                            .into_iter()
                            .flatten()
                            .map(|c| {
                                subscribed += 1;
                                serde_json::json!({"id": subscribed, "channelId": c["id"]})
                            })
                            .collect();
                        let request =
                            serde_json::json!({"op": "subscribe", "subscriptions": subscriptions});
                        let _ = ws.send(tungstenite::Message::text(request.to_string()));
                        if !reading {
                            // Hold the connection open and never read again.
                            std::thread::sleep(Duration::from_secs(3600));
                        }
                    }
                }
                tungstenite::Message::Binary(_) => received += 1,
                tungstenite::Message::Close(_) => break,
                _ => {}
            }
        }
        received
    })
}

/// The cost of `--live`: the same realtime run without it, with a client that reads
/// everything, and with one that subscribes and never reads.
fn live_section(out: &Path, seconds: f64) -> String {
    let mut rows = Vec::new();
    for (tag, client) in [
        ("off", None),
        ("reading", Some(true)),
        ("stalled", Some(false)),
    ] {
        eprintln!("live view cost: {seconds} s realtime run, client {tag}");
        let extra: Vec<&str> = match client {
            Some(_) => vec!["--live", LIVE_ADDR],
            None => vec![],
        };
        let reader = client.map(live_client);
        let r = e2e_with(out, &format!("live-{tag}"), seconds, false, &extra);
        // A stalled client's thread sleeps on; it is not joined (the process exits at the end).
        let read = match (client, reader) {
            (Some(true), Some(h)) => h.join().unwrap_or(0).to_string(),
            (Some(false), _) => "0 (never reads)".into(),
            _ => "-".into(),
        };
        let p = |i: usize, q: &str| r["latency"][i][q].as_f64().unwrap_or(f64::NAN);
        rows.push(format!(
            "| {tag} | {} | {} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {} | {read} |",
            r["ticks"],
            r["missed"],
            p(0, "p50_us"),
            p(0, "p99_us"),
            p(0, "p99_9_us"),
            p(1, "p50_us"),
            p(1, "p99_us"),
            p(1, "p99_9_us"),
            r["rows_dropped"],
        ));
    }
    format!(
        "### Live view cost: {seconds} s realtime `armhil run` of the paper's scenario, `--live` off, with a reading client, with a stalled client\n\n\
         | --live client | ticks | misses | rtt p50 µs | p99 | p99.9 | wake-up lateness p50 µs | p99 | p99.9 | recorder drops | messages read |\n\
         |---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n{}\n\n",
        rows.join("\n")
    )
}

/// `armhil sim`'s real-time factor on `seconds` of the paper's scenario, the lockstep rows'
/// (its plant loop alone: neither the files nor the ideal twin beside it are timed).
fn sim_real_time_factor(out: &Path, seconds: f64) -> f64 {
    let dir = out.join("sim");
    let _ = std::fs::remove_dir_all(&dir);
    let status = Command::new(armhil_bin("armhil"))
        .args([
            "sim",
            "--no-plots",
            "--duration",
            &seconds.to_string(),
            "--out",
        ])
        .arg(&dir)
        .stdout(Stdio::null())
        .status()
        .unwrap();
    stop_if_asked(out);
    assert!(status.success());
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    summary["real_time_factor"].as_f64().unwrap()
}

/// One lockstep run's numbers, read from its report.json.
struct LockstepRun {
    /// The plant loop's real-time factor.
    looped: f64,
    /// The whole command's, start-up, handshake and report files included.
    whole: f64,
    /// The plant step's compute time per tick, p50, µs: tells a fast hour of the host from a
    /// slow one.
    step_p50_us: f64,
    /// Recorder drops.
    dropped: u64,
}

fn lockstep_throughput(out: &Path, seconds: f64, extra: &[&str]) -> LockstepRun {
    let dir = out.join(format!("lockstep{}", extra.join("").replace('-', "")));
    // This report's own folder from an earlier row or round of the same name (a run never
    // overwrites one).
    let _ = std::fs::remove_dir_all(&dir);
    // Each row starts with the disk caught up: the rows before it leave 100 MB and more of
    // recordings not yet written back (this kernel writes back after 600 s), and in ext4's
    // ordered mode the run's closing `fsync` would wait for part of that backlog (by hand: the
    // time outside the loop from about 65 ms to over 200 ms, with 100 MB left dirty before).
    // SAFETY: sync(2) takes no arguments and cannot fail.
    unsafe { libc::sync() };
    let started = Instant::now();
    let status = Command::new(armhil_bin("armhil"))
        .args([
            "run",
            "--domain",
            DOMAIN,
            "--prefix",
            "bench-lockstep",
            "--mode",
            "lockstep",
            "--duration",
            &seconds.to_string(),
        ])
        .args(extra)
        .arg("--out")
        .arg(&dir)
        .stdout(Stdio::null())
        .status()
        .unwrap();
    stop_if_asked(out);
    assert!(status.success());
    let whole = seconds / started.elapsed().as_secs_f64();
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).unwrap();
    let step_p50_us = report["latency"]
        .as_array()
        .and_then(|rows| rows.iter().find(|r| r["name"] == "plant_step_compute"))
        .and_then(|r| r["p50_us"].as_f64())
        .unwrap_or(f64::NAN);
    LockstepRun {
        looped: report["real_time_factor"].as_f64().unwrap(),
        whole,
        step_p50_us,
        dropped: report["rows_dropped"].as_u64().unwrap_or(u64::MAX),
    }
}

/// `median (least-greatest)` of `values`, to one decimal, or two where all are below 10
/// (the ratios, a step's µs).
fn median_cell(values: &[f64]) -> String {
    let (median, least, greatest) = order::median_range(values);
    let digits = if greatest < 10.0 { 2 } else { 1 };
    if values.len() == 1 {
        format!("{median:.digits$}")
    } else {
        format!("{median:.digits$} ({least:.digits$}-{greatest:.digits$})")
    }
}

/// The lockstep table: every setting and the ceiling (`armhil sim`) take turns `rounds`
/// times, so that a host whose speed drifts from one minute to the next slows every row
/// alike; each row's ratio to the ceiling is taken within its round.
fn lockstep_section(out: &Path, seconds: f64, rounds: usize) -> String {
    let settings: [(&str, Vec<&str>); 6] = [
        (
            "events, RT settings (default: both on core 0 at one priority, yielding the core up to 50 µs for the answer)",
            vec![],
        ),
        (
            "events, RT settings, both on core 0, sleeping at once (--lockstep-spin-us 0)",
            vec!["--lockstep-spin-us", "0"],
        ),
        (
            "events, RT settings, cores 0/1, each side spins up to 50 µs for its answer (--controller-cpu 1)",
            vec!["--controller-cpu", "1"],
        ),
        (
            "events, RT settings, cores 0/1, sleeping at once (--controller-cpu 1 --lockstep-spin-us 0)",
            vec!["--controller-cpu", "1", "--lockstep-spin-us", "0"],
        ),
        ("events, --no-rt", vec!["--no-rt"]),
        ("busy-poll, pinned 0/1", vec!["--busy-poll"]),
    ];
    let mut runs: Vec<Vec<LockstepRun>> = settings.iter().map(|_| Vec::new()).collect();
    let mut ceiling = Vec::new();
    for round in 1..=rounds {
        eprintln!("lockstep: {seconds} s of the paper's scenario, round {round}/{rounds}");
        for ((_, extra), row) in settings.iter().zip(runs.iter_mut()) {
            row.push(lockstep_throughput(out, seconds, extra));
        }
        ceiling.push(sim_real_time_factor(out, seconds));
    }
    let mut md = format!(
        "### Lockstep ({seconds} s of the paper's scenario)\n\n\
         The settings and the ceiling took turns in {rounds} rounds; each cell is the median of \
         the rounds (least-greatest), a row's ratio to the ceiling taken within each round.\n\n\
         | settings | loop, x real time | ÷ ceiling of the round | whole command, x real time (start-up, handshake, report files) | plant step p50 µs | recorder drops (most in a round) |\n\
         |---|---:|---:|---:|---:|---:|\n"
    );
    for ((label, _), row) in settings.iter().zip(&runs) {
        let of = |f: fn(&LockstepRun) -> f64| row.iter().map(f).collect::<Vec<_>>();
        let ratios: Vec<f64> = row
            .iter()
            .zip(&ceiling)
            .map(|(run, sim)| run.looped / sim)
            .collect();
        md += &format!(
            "| {label} | {} | {} | {} | {} | {} |\n",
            median_cell(&of(|r| r.looped)),
            median_cell(&ratios),
            median_cell(&of(|r| r.whole)),
            median_cell(&of(|r| r.step_p50_us)),
            row.iter().map(|r| r.dropped).max().unwrap_or(0)
        );
    }
    md += &format!(
        "| ceiling: `armhil sim` of the same scenario (plant stepped in-process, no wire) | {} | 1 | | | |\n\n",
        median_cell(&ceiling)
    );
    // Each round as measured: the loop's real-time factor and, in brackets, its step's p50.
    md += "Each round, loop x real time (plant step p50 µs):\n\n| round | ";
    md += &settings
        .iter()
        .map(|(label, _)| *label)
        .collect::<Vec<_>>()
        .join(" | ");
    md += " | ceiling |\n|---|";
    md += &"---:|".repeat(settings.len() + 1);
    md += "\n";
    for (round, sim) in ceiling.iter().enumerate() {
        md += &format!("| {} |", round + 1);
        for row in &runs {
            let run = &row[round];
            md += &format!(" {:.1} ({:.2}) |", run.looped, run.step_p50_us);
        }
        md += &format!(" {sim:.1} |\n");
    }
    md + "\n"
}

/// The criterion results of the dynamics and plant benches (run before this one by
/// `cargo bench`), with the baselines to compare against.
fn criterion_section() -> String {
    let root = std::env::current_exe()
        .unwrap()
        .parent()
        .unwrap()
        .parent()
        .unwrap()
        .parent()
        .unwrap()
        .join("criterion");
    let baselines = [
        ("irb120/rnea", "Pinocchio 845 ns"),
        ("irb120/crba", "Pinocchio 477 ns"),
        ("irb120/aba", "Pinocchio 1840 ns"),
        ("irb120/gravity", "Pinocchio 526 ns"),
        ("irb120/forward_kinematics", "Pinocchio 258 ns"),
        ("irb120/coriolis_matrix", ""),
        ("irb120/jacobian", ""),
        ("plant_step/rk4_friction", "MuJoCo 11.7 µs"),
        ("plant_step/rk4_no_friction", "MuJoCo 6.2 µs"),
        ("sim_2s/ctc_friction", ""),
        ("sim_2s/ctc_ideal", ""),
    ];
    let mut rows = Vec::new();
    for (name, baseline) in baselines {
        let path = root.join(name).join("new/estimates.json");
        let Ok(text) = std::fs::read_to_string(&path) else {
            continue;
        };
        let Ok(v) = serde_json::from_str::<serde_json::Value>(&text) else {
            continue;
        };
        let Some(ns) = v["median"]["point_estimate"].as_f64() else {
            continue;
        };
        let shown = if ns > 1e6 {
            format!("{:.2} ms", ns / 1e6)
        } else if ns > 1e3 {
            format!("{:.2} µs", ns / 1e3)
        } else {
            format!("{ns:.0} ns")
        };
        rows.push(format!("| {name} | {shown} | {baseline} |"));
    }
    if rows.is_empty() {
        return "\n(No criterion results found: `cargo bench` runs the dynamics and plant benches before this one.)\n".into();
    }
    format!(
        "\n### Dynamics and plant (criterion medians from this `cargo bench`)\n\n| bench | armhil | baseline |\n|---|---:|---|\n{}\n",
        rows.join("\n")
    )
}

/// What `--help` prints.
const USAGE: &str = "\
Timing on the machine's two cores: round trips of armhil's transports beside their floors,
wake-up lateness beside a cyclictest-style baseline, end-to-end realtime runs, the live
view's cost and lockstep throughput. Writes target/bench-report/timing.md (tables, .hgrm
files, PNG plots). The realtime settings (SCHED_FIFO, PM-QoS) need root.

Usage: cargo build --release && cargo bench --bench timing [-- OPTIONS]

Options:
  --quick                 shorter runs (about 2 min instead of 8)
  --transport-only        the round-trip tables alone
  --transports TAG,...    some transport rows only (the floors always run): iox2-events,
                          iox2-stock, iox2-busy, udp, unix
  --rounds R              the transport rows take turns R times (default 5, 3 with --quick)
  --lockstep-only         the lockstep table alone
  --lockstep-rounds R     the lockstep rows and their ceiling take turns R times (default 3,
                          2 with --quick)
  --out DIR               where the report goes (default target/bench-report)
  -h, --help              this text
";

fn main() {
    help::exit_if_asked(USAGE);
    let args: Vec<String> = std::env::args().collect();
    let value = |flag: &str| {
        args.iter()
            .position(|a| a == flag)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    // Ctrl-C: a pong is ended by its ping, as always; the harness ends the row or run in
    // progress and stops with what it saved (see `stop_if_asked`).
    timing::install_stop_handler();
    if value("--role").as_deref() == Some("pong") {
        let transport = Transport::from_tag(&value("--transport").unwrap());
        pong_main(
            transport,
            Path::new(&value("--dir").unwrap()),
            value("--cpu").unwrap().parse().unwrap(),
        );
        return;
    }
    let quick = args.iter().any(|a| a == "--quick");
    let out = PathBuf::from(value("--out").unwrap_or_else(|| "target/bench-report".into()));
    std::fs::create_dir_all(&out).unwrap();
    let (flat_n, paced_n, jitter_n, e2e_s) = if quick {
        (3000, 1000, 3000, 10.0)
    } else {
        (20000, 5000, 10000, 60.0)
    };
    let count = |flag: &str, default: usize| -> usize {
        value(flag).map_or(default, |r| {
            r.parse().ok().filter(|&r| r > 0).unwrap_or_else(|| {
                eprintln!("{flag} takes a whole number above 0, not {r:?}");
                std::process::exit(2)
            })
        })
    };
    // `--rounds R`: the transport rows take turns R times (5; 3 with --quick).
    let rounds = count("--rounds", if quick { 3 } else { 5 });
    // `--lockstep-rounds R`: the lockstep rows and their ceiling, R times (3; 2 with --quick).
    let lockstep_rounds = count("--lockstep-rounds", if quick { 2 } else { 3 });
    let lockstep_seconds = if quick { 5.0 } else { 20.0 };
    let mut md = format!(
        "# armhil timing report\n\nMachine: {} vCPU, {}; `cargo bench --bench timing{}`; ping on core 0. \
         All rows of a table were measured in the same run; the transport rows took turns in {} rounds, \
         each with its share of the round trips; /dev/cpu_dma_latency is held at 0 by the \
         harness during the transport rows (as armhil and cyclictest do). Payloads: the wire's \
         296-byte state and 168-byte torque.\n\n",
        std::thread::available_parallelism().map_or(0, |n| n.get()),
        std::fs::read_to_string("/proc/sys/kernel/osrelease").unwrap_or_default().trim(),
        if quick { " -- --quick" } else { "" },
        rounds
    );
    let _dma = timing::apply_rt(&RtOptions {
        cpu_dma_latency_zero: true,
        ..Default::default()
    });

    if args.iter().any(|a| a == "--lockstep-only") {
        md += &lockstep_section(&out, lockstep_seconds, lockstep_rounds);
        std::fs::write(out.join("timing.md"), &md).unwrap();
        println!("{md}");
        domain::remove_domain(DOMAIN);
        return;
    }

    // Transport (`--transports TAG,TAG` for some rows only; the floors are always run).
    let chosen: Vec<Transport> = match value("--transports") {
        Some(tags) => Transport::ALL
            .into_iter()
            .filter(|t| {
                [Transport::Pipe, Transport::Futex, Transport::ShmSpin].contains(t)
                    || tags.split(',').any(|tag| tag == t.tag())
            })
            .collect(),
        None => Transport::ALL.to_vec(),
    };
    for paced in [true, false] {
        let n = if paced { paced_n } else { flat_n };
        let mut rows = Vec::new();
        let mut histograms = Vec::new();
        for pong_cpu in [1usize, 0] {
            // The rows take turns, `rounds` times, each with its share of the round trips:
            // a host that slows down for a while slows every row alike.
            let mut measured: Vec<(Transport, LatencyHistogram)> = Vec::new();
            for round in 1..=rounds {
                for &t in &chosen {
                    // Two spinning peers on one core only take turns at the scheduler's pace.
                    let n: usize = if pong_cpu == 0 && t.spins() {
                        n.min(200)
                    } else {
                        n
                    };
                    let share = n.div_ceil(rounds);
                    eprintln!(
                        "transport: {} paced={paced} pong core {pong_cpu}, round {round}/{rounds}, {share} round trips",
                        t.name()
                    );
                    let h = transport_row(t, pong_cpu, paced, share);
                    stop_if_asked(&out); // a row that Ctrl-C cut short is not kept
                    match measured.iter_mut().find(|(m, _)| *m == t) {
                        Some((_, all)) => all.histogram.add(&h.histogram).unwrap(),
                        None => measured.push((t, h)),
                    }
                }
            }
            let of = |wanted: Transport| &measured.iter().find(|(t, _)| *t == wanted).unwrap().1;
            // The blocking floor: the faster of the two at p50, in this run.
            let (pipe, futex) = (of(Transport::Pipe), of(Transport::Futex));
            let blocking = if futex.percentile_us(50.0) <= pipe.percentile_us(50.0) {
                futex
            } else {
                pipe
            };
            let shm = of(Transport::ShmSpin);
            for (t, h) in &measured {
                let floor = if t.spins() { shm } else { blocking };
                rows.push(row(h, Some(floor)));
                write_hgrm(&out, h);
            }
            histograms.extend(measured.into_iter().map(|(_, h)| h));
        }
        let label = if paced { "paced at 1 kHz" } else { "flat out" };
        md += &table(
            &format!("Round trip, {label}"),
            &rows,
            "÷ floor p50 / p99 (blocking rows: the faster of pipe and futex at p50; polling rows: shm spin)",
        );
        let png = format!("transport-{}.png", if paced { "paced" } else { "flat" });
        let cross: Vec<&LatencyHistogram> = histograms
            .iter()
            .filter(|h| h.name.ends_with("cores 0/1"))
            .collect();
        armhil::plot::plot_percentiles(
            &out.join(&png),
            &format!("Round trip, {label}, cores 0/1"),
            &cross,
        )
        .unwrap();
        md += &format!("\n![{label}]({png})\n\n");
        checkpoint(&out, &md);
    }

    if args.iter().any(|a| a == "--transport-only") {
        std::fs::write(out.join("timing.md"), &md).unwrap();
        println!("{md}");
        domain::remove_domain(DOMAIN);
        return;
    }

    // Loop jitter.
    eprintln!("jitter: 5 rows x {jitter_n} ticks");
    let baseline = jitter_row(
        "cyclictest-style baseline (FIFO 80, ms grid, plain sleep)",
        TickWait::Sleep,
        true,
        0,
        jitter_n,
    );
    let half_ms = 500_000;
    let spin = TickWait::SleepThenSpin { spin_ns: 50_000 };
    let jitter = [
        jitter_row(
            "plain sleep, SCHED_OTHER",
            TickWait::Sleep,
            false,
            half_ms,
            jitter_n,
        ),
        jitter_row(
            "plain sleep, SCHED_FIFO",
            TickWait::Sleep,
            true,
            half_ms,
            jitter_n,
        ),
        jitter_row(
            "sleep-then-spin, SCHED_OTHER",
            spin,
            false,
            half_ms,
            jitter_n,
        ),
        jitter_row(
            "sleep-then-spin, SCHED_FIFO (armhil default)",
            spin,
            true,
            half_ms,
            jitter_n,
        ),
    ];
    let mut rows = vec![row(&baseline, None)];
    rows.extend(jitter.iter().map(|h| {
        format!(
            "{} {:.2} |",
            row(h, None).trim_end_matches(" |"),
            h.percentile_us(99.9) / baseline.percentile_us(99.9)
        )
    }));
    md += &table(
        "Wake-up lateness at 1 kHz, core 0",
        &rows,
        "÷ baseline p99.9",
    );
    let all: Vec<&LatencyHistogram> = std::iter::once(&baseline).chain(jitter.iter()).collect();
    armhil::plot::plot_percentiles(&out.join("jitter.png"), "Wake-up lateness at 1 kHz", &all)
        .unwrap();
    md += "\n![jitter](jitter.png)\n\n";
    for h in &all {
        write_hgrm(&out, h);
    }
    checkpoint(&out, &md);
    let late_baseline = {
        let hist = &baseline.histogram;
        hist.len() - hist.count_between(0, 500_000)
    };

    // End to end, the live view and lockstep: armhil's own commands, started as a user would.
    unpin();
    let mut e2e_rows = Vec::new();
    for (tag, hog) in [("idle", false), ("hog", true)] {
        eprintln!("end to end: {e2e_s} s realtime run, {tag}");
        let r = e2e(&out, tag, e2e_s, hog);
        let rtt = &r["latency"][0];
        e2e_rows.push(format!(
            "| {tag} | {} | {} | {:.3} % | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} |",
            r["ticks"],
            r["missed"],
            r["compliance_percent"].as_f64().unwrap(),
            rtt["p50_us"].as_f64().unwrap(),
            rtt["p90_us"].as_f64().unwrap(),
            rtt["p99_us"].as_f64().unwrap(),
            rtt["p99_9_us"].as_f64().unwrap(),
            rtt["max_us"].as_f64().unwrap()
        ));
    }
    md += &format!(
        "### End to end: {e2e_s} s realtime `armhil run` of the paper's scenario, deadline 500 µs\n\n\
         | load | ticks | misses | compliance | rtt p50 µs | p90 | p99 | p99.9 | max |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|\n{}\n\n\
         Baseline wake-ups later than 500 µs in the jitter run: {late_baseline} of {} \
         (the floor for deadline misses on this VM). Latency plots: e2e-idle/latency.png, e2e-hog/latency.png.\n\n",
        e2e_rows.join("\n"),
        baseline.count()
    );
    checkpoint(&out, &md);

    md += &live_section(&out, e2e_s.min(30.0));
    checkpoint(&out, &md);

    md += &lockstep_section(&out, lockstep_seconds, lockstep_rounds);
    md += &criterion_section();
    std::fs::write(out.join("timing.md"), &md).unwrap();
    println!("{md}");
    println!("wrote {}", out.join("timing.md").display());
    domain::remove_domain(DOMAIN);
}

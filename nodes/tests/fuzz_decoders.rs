//! Mutation fuzzing of every decoder that faces input, on the stable toolchain: CDR of each
//! message type the suite subscribes to or records, the rosbag2 MCAP reader (the MCAP
//! bytes and `metadata.yaml`), the nodes' ROS 2 params files and command lines
//! (`--ros-args`), the `handover` command line, and the DMP and policy files. Seeds are real: the scenario bags in `bags/` and `../shared/bags/`, the
//! shipped params and model files, and the message types' encodings.
//!
//! Every mutated input must give a value or a clear error: no panic, and no single
//! allocation larger than a small multiple of the input (a length field claiming more than
//! the input holds must not be believed). This test counts allocations with its own global
//! allocator, so it is the only test in this binary.
//!
//! A short run is in the test command (`HSR_FUZZ_SCALE` 5: about 190,000 inputs);
//! `scripts/fuzz.sh` runs a long one (`HSR_FUZZ_SCALE`, `HSR_FUZZ_SEED`).

use std::{
    alloc::{GlobalAlloc, Layout, System},
    cell::Cell,
    collections::HashMap,
    panic::AssertUnwindSafe,
    path::{Path, PathBuf},
    time::Instant,
};

use serde::{de::DeserializeOwned, Serialize};

use hsr_handover::{
    handover::params::ExecutorParams,
    io::bag::{cdr_decode, cdr_encode, BagReader},
    policy::upper_level::LinearPolicy,
    rng::Rng,
    skill::dmp::CartesianDmp,
};
use hsr_handover_nodes::{
    context_estimator, dispatch_msg_type, fake_hsr, handover_policy,
    ros::{params, NodeParams},
    RosArgs,
};
use hsr_handover_tests::repo;

/// The largest single allocation of this thread while its `WATCH` is set. Per thread: the
/// other tests of the binary allocate at the same time.
struct Counting;
thread_local! {
    static WATCH: Cell<bool> = const { Cell::new(false) };
    static LARGEST: Cell<usize> = const { Cell::new(0) };
}

/// Notes an allocation of `size` bytes if this thread is watched. Const-initialised thread
/// locals without a destructor never allocate, so this is safe inside the allocator.
fn note(size: usize) {
    let _ = WATCH.try_with(|w| {
        if w.get() {
            let _ = LARGEST.try_with(|l| l.set(l.get().max(size)));
        }
    });
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        note(l.size());
        unsafe { System.alloc(l) }
    }
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        note(l.size());
        unsafe { System.alloc_zeroed(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new: usize) -> *mut u8 {
        note(new);
        unsafe { System.realloc(p, l, new) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Allocation allowed per input: this many times its size, plus a constant for the
/// decoders' own tables (parsers, formatting of the error).
const ALLOC_FACTOR: usize = 16;
const ALLOC_SLACK: usize = 256 * 1024;

/// What one target did.
#[derive(Default)]
struct Tally {
    inputs: usize,
    accepted: usize,
    largest: usize,
    largest_input: usize,
    corpus: usize,
    seconds: f64,
}

/// Runs `decode` on `input` and checks it: no panic, allocations bounded. `Ok(true)` if it
/// decoded.
fn check(
    target: &str,
    input: &[u8],
    seed: u64,
    tally: &mut Tally,
    decode: impl FnOnce() -> bool,
) -> Result<(), String> {
    LARGEST.with(|l| l.set(0));
    WATCH.with(|w| w.set(true));
    let r = std::panic::catch_unwind(AssertUnwindSafe(decode));
    WATCH.with(|w| w.set(false));
    let largest = LARGEST.with(|l| l.get());
    tally.inputs += 1;
    let hex: String = input.iter().take(96).map(|b| format!("{b:02x}")).collect();
    match r {
        Err(_) => Err(format!(
            "{target}: a panic on a {}-byte input (first bytes {hex}); HSR_FUZZ_SEED={seed}",
            input.len()
        )),
        Ok(ok) => {
            let allowed = ALLOC_FACTOR * input.len() + ALLOC_SLACK;
            if largest > allowed {
                return Err(format!(
                    "{target}: a {largest}-byte allocation for a {}-byte input (first bytes {hex}); HSR_FUZZ_SEED={seed}",
                    input.len()
                ));
            }
            tally.accepted += usize::from(ok);
            tally.largest = tally.largest.max(largest);
            tally.largest_input = tally.largest_input.max(input.len());
            Ok(())
        }
    }
}

/// One random mutation of `seed` (bit flips, random bytes, truncation, insertion,
/// deletion, duplication, a length-like field set to an extreme).
fn mutate(rng: &mut Rng, seed: &[u8]) -> Vec<u8> {
    let mut v = seed.to_vec();
    let edits = 1 + rng.next_u64() % 4;
    for _ in 0..edits {
        let len = v.len();
        let at = |rng: &mut Rng, n: usize| (rng.next_u64() % (n as u64 + 1)) as usize;
        match rng.next_u64() % 8 {
            0 if len > 0 => {
                let i = at(rng, len - 1);
                v[i] ^= 1 << (rng.next_u64() % 8);
            }
            1 if len > 0 => {
                let i = at(rng, len - 1);
                v[i] = rng.next_u64() as u8;
            }
            2 => v.truncate(at(rng, len)),
            3 => {
                let i = at(rng, len);
                let n = 1 + rng.next_u64() % 16;
                let bytes: Vec<u8> = (0..n).map(|_| rng.next_u64() as u8).collect();
                v.splice(i..i, bytes);
            }
            4 if len >= 4 => {
                // a length or count field claiming far more than there is
                let i = at(rng, (len - 4) / 4) * 4;
                let value: u32 = match rng.next_u64() % 5 {
                    0 => u32::MAX,
                    1 => 0x7fff_ffff,
                    2 => 0x0100_0000,
                    3 => (len as u32).wrapping_mul(8),
                    _ => 0,
                };
                v[i..i + 4].copy_from_slice(&value.to_le_bytes());
            }
            5 if len > 0 => {
                let a = at(rng, len - 1);
                let b = (a + 1 + at(rng, 63)).min(len);
                let piece = v[a..b].to_vec();
                let i = at(rng, len);
                v.splice(i..i, piece);
            }
            6 if len > 0 => {
                let a = at(rng, len - 1);
                let b = (a + 1 + at(rng, 63)).min(len);
                v.drain(a..b);
            }
            _ => {
                // an extreme number where a number was (text inputs)
                let words = [
                    "NaN", "-1", "1e308", "-inf", "0", "''", "[]", "{", "\n  x: 1",
                ];
                let w = words[(rng.next_u64() % words.len() as u64) as usize];
                let i = at(rng, len);
                v.splice(i..i, w.bytes());
            }
        }
    }
    v
}

fn scale() -> usize {
    std::env::var("HSR_FUZZ_SCALE")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(5)
}

/// Raw CDR payloads per message type in the bags under `dirs` (at most 20 per topic).
fn bag_samples(dirs: &[PathBuf]) -> HashMap<String, Vec<Vec<u8>>> {
    let mut out: HashMap<String, Vec<Vec<u8>>> = HashMap::new();
    for d in dirs {
        let Ok(bag) = BagReader::open(d) else {
            continue;
        };
        let mut per_topic: HashMap<String, usize> = HashMap::new();
        for m in bag.messages().flatten() {
            let n = per_topic.entry(m.topic.clone()).or_default();
            if *n < 20 {
                *n += 1;
                if let Ok(t) = bag.topic(&m.topic) {
                    out.entry(t.type_name.clone()).or_default().push(m.data);
                }
            }
        }
    }
    out
}

fn bag_dirs() -> Vec<PathBuf> {
    let mut dirs = Vec::new();
    for root in [repo("bags"), repo("../shared/bags")] {
        if let Ok(rd) = std::fs::read_dir(&root) {
            for e in rd.flatten() {
                if e.path().is_dir() {
                    dirs.push(e.path());
                }
            }
        }
    }
    dirs.sort();
    dirs
}

/// Random values of any serde type: a structure-aware seed for each message type (every
/// field filled, sequences of 0–3 elements, strings of 0–11 characters).
mod random_value {
    use hsr_handover::rng::Rng;
    use serde::de::{self, DeserializeSeed, Visitor};

    #[derive(Debug)]
    pub struct Error(String);
    impl std::fmt::Display for Error {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str(&self.0)
        }
    }
    impl std::error::Error for Error {}
    impl de::Error for Error {
        fn custom<T: std::fmt::Display>(msg: T) -> Self {
            Error(msg.to_string())
        }
    }

    pub struct Random<'a>(pub &'a mut Rng);

    struct Seq<'a, 'b> {
        rng: &'b mut Random<'a>,
        left: usize,
    }

    impl<'de> de::SeqAccess<'de> for Seq<'_, '_> {
        type Error = Error;
        fn next_element_seed<T: DeserializeSeed<'de>>(
            &mut self,
            seed: T,
        ) -> Result<Option<T::Value>, Error> {
            if self.left == 0 {
                return Ok(None);
            }
            self.left -= 1;
            seed.deserialize(&mut *self.rng).map(Some)
        }
        fn size_hint(&self) -> Option<usize> {
            Some(self.left)
        }
    }

    impl Random<'_> {
        fn n(&mut self, below: u64) -> u64 {
            self.0.next_u64() % below
        }
        fn seq<'de, V: Visitor<'de>>(&mut self, len: usize, v: V) -> Result<V::Value, Error> {
            v.visit_seq(Seq {
                rng: self,
                left: len,
            })
        }
    }

    macro_rules! int {
        ($($m:ident $visit:ident $t:ty),*) => {$(
            fn $m<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> {
                let x = self.0.next_u64();
                // small values mostly (enum-like fields), sometimes any
                let x = if x % 4 == 0 { x } else { x % 8 };
                v.$visit(x as $t)
            }
        )*};
    }

    impl<'de> de::Deserializer<'de> for &mut Random<'_> {
        type Error = Error;
        fn deserialize_any<V: Visitor<'de>>(self, _v: V) -> Result<V::Value, Error> {
            Err(Error("self-describing formats are not generated".into()))
        }
        int!(deserialize_u8 visit_u8 u8, deserialize_u16 visit_u16 u16,
             deserialize_u32 visit_u32 u32, deserialize_u64 visit_u64 u64,
             deserialize_i8 visit_i8 i8, deserialize_i16 visit_i16 i16,
             deserialize_i32 visit_i32 i32, deserialize_i64 visit_i64 i64);
        fn deserialize_bool<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> {
            v.visit_bool(self.n(2) == 1)
        }
        fn deserialize_f32<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> {
            v.visit_f32(self.0.range(-10.0, 10.0) as f32)
        }
        fn deserialize_f64<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> {
            v.visit_f64(self.0.range(-10.0, 10.0))
        }
        fn deserialize_char<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> {
            v.visit_char((b'a' + self.n(26) as u8) as char)
        }
        fn deserialize_str<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> {
            self.deserialize_string(v)
        }
        fn deserialize_string<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> {
            let len = self.n(12);
            let s: String = (0..len)
                .map(|_| (b'a' + self.n(26) as u8) as char)
                .collect();
            v.visit_string(s)
        }
        fn deserialize_bytes<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> {
            self.deserialize_byte_buf(v)
        }
        fn deserialize_byte_buf<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> {
            let len = self.n(8);
            v.visit_byte_buf((0..len).map(|_| self.n(256) as u8).collect())
        }
        fn deserialize_option<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> {
            if self.n(2) == 0 {
                v.visit_none()
            } else {
                v.visit_some(self)
            }
        }
        fn deserialize_unit<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> {
            v.visit_unit()
        }
        fn deserialize_unit_struct<V: Visitor<'de>>(
            self,
            _: &'static str,
            v: V,
        ) -> Result<V::Value, Error> {
            v.visit_unit()
        }
        fn deserialize_newtype_struct<V: Visitor<'de>>(
            self,
            _: &'static str,
            v: V,
        ) -> Result<V::Value, Error> {
            v.visit_newtype_struct(self)
        }
        fn deserialize_seq<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> {
            let len = self.n(4) as usize;
            self.seq(len, v)
        }
        fn deserialize_tuple<V: Visitor<'de>>(self, len: usize, v: V) -> Result<V::Value, Error> {
            self.seq(len, v)
        }
        fn deserialize_tuple_struct<V: Visitor<'de>>(
            self,
            _: &'static str,
            len: usize,
            v: V,
        ) -> Result<V::Value, Error> {
            self.seq(len, v)
        }
        fn deserialize_map<V: Visitor<'de>>(self, _v: V) -> Result<V::Value, Error> {
            Err(Error("maps are not in ROS messages".into()))
        }
        fn deserialize_struct<V: Visitor<'de>>(
            self,
            _: &'static str,
            fields: &'static [&'static str],
            v: V,
        ) -> Result<V::Value, Error> {
            self.seq(fields.len(), v)
        }
        fn deserialize_enum<V: Visitor<'de>>(
            self,
            _: &'static str,
            _: &'static [&'static str],
            _v: V,
        ) -> Result<V::Value, Error> {
            Err(Error("enums are not in ROS messages".into()))
        }
        fn deserialize_identifier<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> {
            self.deserialize_u32(v)
        }
        fn deserialize_ignored_any<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> {
            v.visit_unit()
        }
    }
}

/// CDR of one message type: the default message, 20 random ones, and recorded ones,
/// mutated.
fn fuzz_cdr<T>(
    ty: &str,
    samples: &HashMap<String, Vec<Vec<u8>>>,
    n: usize,
    seed: u64,
) -> Result<Tally, String>
where
    T: Serialize + DeserializeOwned + Default,
{
    let mut corpus = vec![cdr_encode(&T::default()).map_err(|e| e.to_string())?];
    let mut gen = Rng::new(seed ^ 0x5EED ^ ty.len() as u64);
    for _ in 0..20 {
        let v = T::deserialize(&mut random_value::Random(&mut gen))
            .map_err(|e| format!("{ty}: no random value: {e}"))?;
        let bytes = cdr_encode(&v).map_err(|e| e.to_string())?;
        if cdr_decode::<T>(&bytes).is_err() {
            return Err(format!(
                "{ty}: a random message does not decode after encoding"
            ));
        }
        corpus.push(bytes);
    }
    corpus.extend(samples.get(ty).cloned().unwrap_or_default());
    for s in &corpus[1..] {
        if cdr_decode::<T>(s).is_err() {
            return Err(format!("{ty}: a recorded message does not decode"));
        }
    }
    let mut rng = Rng::new(seed ^ ty.len() as u64);
    let mut tally = Tally {
        corpus: corpus.len(),
        ..Tally::default()
    };
    let started = Instant::now();
    for k in 0..n {
        let base = &corpus[k % corpus.len()];
        let input = mutate(&mut rng, base);
        check(&format!("CDR {ty}"), &input, seed, &mut tally, || {
            cdr_decode::<T>(&input).is_ok()
        })?;
    }
    tally.seconds = started.elapsed().as_secs_f64();
    Ok(tally)
}

/// Decodes every message of an opened bag as its topic's type.
fn read_all(bag: &BagReader) -> bool {
    fn decode<T: DeserializeOwned>(data: &[u8]) -> bool {
        cdr_decode::<T>(data).is_ok()
    }
    let mut all = true;
    for m in bag.messages() {
        match m {
            Ok(m) => {
                let ty = bag.topic(&m.topic).map_or("", |t| t.type_name.as_str());
                all &= dispatch_msg_type!(ty, decode(&m.data), false);
            }
            Err(_) => return false,
        }
    }
    all
}

/// The bag reader: a copy of each scenario bag with its MCAP file or its `metadata.yaml`
/// mutated (and cut at every 1/16 of the file).
fn fuzz_bags(dirs: &[PathBuf], n: usize, seed: u64) -> Result<Tally, String> {
    let mut rng = Rng::new(seed ^ 0xBA6);
    let suite_bags = dirs.iter().filter(|d| d.starts_with(repo("bags"))).count();
    let mut tally = Tally {
        corpus: suite_bags,
        ..Tally::default()
    };
    let started = Instant::now();
    let work = std::env::temp_dir().join(format!("hsr_fuzz_bags_{}", std::process::id()));
    let suite: Vec<&PathBuf> = dirs
        .iter()
        .filter(|d| d.starts_with(repo("bags")))
        .collect();
    for (k, dir) in suite.iter().cycle().take(n).enumerate() {
        let Ok(bag) = BagReader::open(dir) else {
            return Err(format!("{}: the seed bag does not open", dir.display()));
        };
        let mcap = bag.files()[0].to_path_buf();
        let mcap_bytes = std::fs::read(&mcap).map_err(|e| e.to_string())?;
        let meta_bytes = std::fs::read(dir.join("metadata.yaml")).map_err(|e| e.to_string())?;
        let _ = std::fs::remove_dir_all(&work);
        std::fs::create_dir_all(&work).map_err(|e| e.to_string())?;
        let mcap_name = mcap.file_name().expect("a file name");
        let (mcap_in, meta_in) = match k % 3 {
            0 => (mutate(&mut rng, &mcap_bytes), meta_bytes.clone()),
            1 => (mcap_bytes.clone(), mutate(&mut rng, &meta_bytes)),
            _ => {
                let cut = mcap_bytes.len() * (k / 3 % 16) / 16;
                (mcap_bytes[..cut].to_vec(), meta_bytes.clone())
            }
        };
        std::fs::write(work.join(mcap_name), &mcap_in).map_err(|e| e.to_string())?;
        std::fs::write(work.join("metadata.yaml"), &meta_in).map_err(|e| e.to_string())?;
        // the whole file is read into memory: the allowance is per byte of both files
        let both: Vec<u8> = mcap_in.iter().chain(&meta_in).copied().collect();
        let r = check("bag", &both, seed, &mut tally, || {
            match BagReader::open(&work) {
                Ok(b) => read_all(&b),
                Err(e) => {
                    assert!(!e.to_string().is_empty());
                    false
                }
            }
        });
        if let Err(e) = r {
            // keep the input for a look
            let kept = std::env::temp_dir().join("hsr_fuzz_failed_bag");
            let _ = std::fs::remove_dir_all(&kept);
            let _ = std::fs::rename(&work, &kept);
            return Err(format!("{e} (the bag is in {})", kept.display()));
        }
    }
    let _ = std::fs::remove_dir_all(&work);
    tally.seconds = started.elapsed().as_secs_f64();
    Ok(tally)
}

/// Text files read by `load(path)`: each mutated and written to a temporary file.
fn fuzz_file(
    name: &str,
    seeds: &[PathBuf],
    n: usize,
    seed: u64,
    load: impl Fn(&Path) -> bool,
) -> Result<Tally, String> {
    let mut rng = Rng::new(seed ^ name.len() as u64 ^ 0xF11E);
    let mut tally = Tally {
        corpus: seeds.len(),
        ..Tally::default()
    };
    let started = Instant::now();
    let texts: Vec<Vec<u8>> = seeds
        .iter()
        .map(|p| std::fs::read(p).map_err(|e| format!("{}: {e}", p.display())))
        .collect::<Result<_, _>>()?;
    for p in seeds {
        if !load(p) {
            return Err(format!("{name}: the shipped {} does not load", p.display()));
        }
    }
    let tmp = std::env::temp_dir().join(format!("hsr_fuzz_{name}_{}.yaml", std::process::id()));
    for k in 0..n {
        let input = mutate(&mut rng, &texts[k % texts.len()]);
        std::fs::write(&tmp, &input).map_err(|e| e.to_string())?;
        check(name, &input, seed, &mut tally, || load(&tmp))?;
    }
    let _ = std::fs::remove_file(&tmp);
    tally.seconds = started.elapsed().as_secs_f64();
    Ok(tally)
}

/// A node's params file as the node reads it (`--ros-args --params-file F`), checked.
fn node_params<P: NodeParams>(path: &Path, node: &str) -> bool {
    let Ok(args) = RosArgs::parse([
        "--ros-args".to_string(),
        "--params-file".to_string(),
        path.display().to_string(),
    ]) else {
        return false;
    };
    match params::load::<P>(&args, &format!("/{node}"), node) {
        Ok(p) => p.check().is_ok(),
        Err(e) => {
            assert!(!e.to_string().is_empty());
            false
        }
    }
}

/// Command lines: `args` joined by NUL, mutated, split again, then given to `parse`.
fn fuzz_args(
    name: &str,
    seeds: &[Vec<String>],
    n: usize,
    seed: u64,
    parse: impl Fn(Vec<String>) -> bool,
) -> Result<Tally, String> {
    let mut rng = Rng::new(seed ^ name.len() as u64 ^ 0xA265);
    let mut tally = Tally {
        corpus: seeds.len(),
        ..Tally::default()
    };
    let started = Instant::now();
    for s in seeds {
        if !parse(s.clone()) {
            return Err(format!("{name}: the seed {s:?} is refused"));
        }
    }
    for k in 0..n {
        let joined = seeds[k % seeds.len()].join("\0");
        let input = mutate(&mut rng, joined.as_bytes());
        let args: Vec<String> = String::from_utf8_lossy(&input)
            .split('\0')
            .map(str::to_string)
            .collect();
        check(name, &input, seed, &mut tally, || parse(args))?;
    }
    tally.seconds = started.elapsed().as_secs_f64();
    Ok(tally)
}

/// A node's command line as the node reads it: ROS arguments, then its params (defaults,
/// files, `-p`), checked, and a remapped topic resolved.
fn node_command_line(args: Vec<String>) -> bool {
    let Ok(ros) = RosArgs::parse(args) else {
        return false;
    };
    let _ = ros.resolve_topic("fake_hsr", "/", "/joint_states");
    match params::load::<fake_hsr::Params>(&ros, "/fake_hsr", "fake_hsr") {
        Ok(p) => p.check().is_ok(),
        Err(e) => {
            assert!(!e.to_string().is_empty());
            false
        }
    }
}

#[test]
fn mutated_inputs_get_a_value_or_a_clear_error() {
    let seed: u64 = std::env::var("HSR_FUZZ_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(2026);
    // The harness itself: a panic and an allocation beyond the input are caught.
    let quiet = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let mut t = Tally::default();
    let panicked = check("self-check", b"abc", seed, &mut t, || panic!("on purpose"));
    let hoarded = check("self-check", b"abc", seed, &mut t, || {
        std::hint::black_box(vec![0u8; 4 << 20]).len() > 1
    });
    std::panic::set_hook(quiet);
    assert!(
        panicked.is_err() && hoarded.is_err(),
        "the harness must catch both"
    );

    let k = scale();
    let dirs = bag_dirs();
    let samples = bag_samples(&dirs);
    let mut report: Vec<(String, Tally)> = Vec::new();
    let types: Vec<&str> = hsr_handover_nodes::topics::SUITE_TOPICS
        .iter()
        .map(|(_, ty, _)| *ty)
        .chain([
            "vision_msgs/msg/Detection2DArray",
            "vision_msgs/msg/Detection3DArray",
            "geometry_msgs/msg/WrenchStamped",
            "geometry_msgs/msg/PoseStamped",
            "geometry_msgs/msg/Twist",
            "rosgraph_msgs/msg/Clock",
            "hri_msgs/msg/BodyPosture",
            "sensor_msgs/msg/LaserScan",
        ])
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .collect();
    for ty in types {
        let t = dispatch_msg_type!(
            ty,
            fuzz_cdr(ty, &samples, 2_000 * k, seed),
            Err(format!("{ty}: not a type the suite knows"))
        );
        report.push((format!("CDR {ty}"), t.unwrap_or_else(|e| panic!("{e}"))));
    }
    let t = fuzz_bags(&dirs, 150 * k, seed).unwrap_or_else(|e| panic!("{e}"));
    report.push(("rosbag2 MCAP bag + metadata.yaml".into(), t));
    let p = |f: &str| repo(&format!("params/{f}"));
    for (name, file, load) in [
        (
            "params fake_hsr",
            "fake_hsr.yaml",
            (|path: &Path| node_params::<fake_hsr::Params>(path, "fake_hsr")) as fn(&Path) -> bool,
        ),
        (
            "params context_estimator",
            "context_estimator.yaml",
            |path| node_params::<context_estimator::Params>(path, "context_estimator"),
        ),
        ("params handover_policy", "handover_policy.yaml", |path| {
            node_params::<handover_policy::Params>(path, "handover_policy")
        }),
        ("params dmp_executor", "dmp_executor.yaml", |path| {
            node_params::<ExecutorParams>(path, "dmp_executor")
        }),
        ("policy file", "models/handover_policy.yaml", |path| {
            LinearPolicy::load(path).is_ok()
        }),
        ("DMP file", "models/handover_dmp.yaml", |path| {
            CartesianDmp::load_yaml(path).is_ok()
        }),
    ] {
        let t = fuzz_file(name, &[p(file)], 400 * k, seed, load).unwrap_or_else(|e| panic!("{e}"));
        report.push((name.to_string(), t));
    }
    let strings = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    let file = p("fake_hsr.yaml").display().to_string();
    let node_seeds = vec![
        strings(&["--ros-args", "--params-file", &file]),
        strings(&[
            "--ros-args",
            "-p",
            "rate_hz:=50.0",
            "-p",
            "receiver.behaviour:=takes",
            "-r",
            "/joint_states:=/hsr/joint_states",
            "-r",
            "__ns:=/robot",
            "-r",
            "__node:=hsr",
        ]),
        strings(&[
            "--ros-args",
            "--params-file",
            &file,
            "-p",
            "use_sim_time:=true",
            "--",
        ]),
    ];
    let t = fuzz_args(
        "node command line",
        &node_seeds,
        1_000 * k,
        seed,
        node_command_line,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    report.push(("node command line (--ros-args)".into(), t));
    let cli_seeds = vec![
        strings(&[
            "handover",
            "bag",
            "play",
            "bags/receiver_standing",
            "--rate",
            "2",
        ]),
        strings(&["handover", "execute", "--fragility", "0.5", "--counter"]),
        strings(&["handover", "simulate", "--runs", "10", "--noise", "0.5"]),
        strings(&[
            "handover",
            "bag",
            "record",
            "--all",
            "-o",
            "/tmp/x",
            "--duration",
            "5",
        ]),
    ];
    let cli = hsr_handover_nodes::cli::command();
    let t = fuzz_args(
        "handover command line",
        &cli_seeds,
        1_000 * k,
        seed,
        |args| cli.clone().try_get_matches_from(args).is_ok(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    report.push(("handover command line (parsing)".into(), t));

    let (mut inputs, mut seconds) = (0, 0.0);
    for (name, t) in &report {
        println!(
            "{name:58} {:3} seeds, {:6} inputs, {:5.1} % decoded, {:8.0} inputs/s, largest allocation {:6.1} KiB (inputs up to {:.1} KiB)",
            t.corpus,
            t.inputs,
            100.0 * t.accepted as f64 / t.inputs.max(1) as f64,
            t.inputs as f64 / t.seconds.max(1e-9),
            t.largest as f64 / 1024.0,
            t.largest_input as f64 / 1024.0
        );
        inputs += t.inputs;
        seconds += t.seconds;
    }
    println!(
        "{inputs} mutated inputs (seed {seed}) in {seconds:.1} s: 0 panics, 0 allocations over {ALLOC_FACTOR}x the input + {} KiB",
        ALLOC_SLACK / 1024
    );
}

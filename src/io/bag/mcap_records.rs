//! A structural check of an MCAP file's records before the `mcap` crate parses it.
//!
//! The `mcap` crate parses records with `binrw`, which reserves a string's or byte array's
//! claimed length before reading it: one flipped length byte in a corrupt bag asks for
//! gigabytes (found by `nodes/tests/fuzz_decoders.rs`: 1.9 GB for a 170 kB bag). This walks the
//! records (and those inside uncompressed chunks) and checks every length prefix of the
//! record types of the MCAP specification against the bytes its record really has. Unknown
//! opcodes are skipped, as the specification asks; a record cut off by the end of the file
//! is left to the reader, which reports the truncation without parsing it.

/// The 8 bytes an MCAP file starts and ends with.
const MCAP_MAGIC: &[u8] = mcap::MAGIC;

/// Where a length prefix claims more than its record holds.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("record at byte {offset} (opcode 0x{opcode:02x}): {what} claims {claimed} bytes, only {available} are left")]
pub struct LengthError {
    pub offset: usize,
    pub opcode: u8,
    pub what: &'static str,
    pub claimed: u64,
    pub available: usize,
}

/// Why the check of a record stops early: the record is too short for its fixed fields
/// (the reader's to report), or a length claims too much.
enum Stop {
    Short,
    Bad(LengthError),
}

type Step<T> = Result<T, Stop>;

/// Reads the fields of one record, checking each length against the record's end.
struct Fields<'a> {
    data: &'a [u8],
    at: usize,
    offset: usize,
    opcode: u8,
}

impl<'a> Fields<'a> {
    fn bad(&self, what: &'static str, claimed: u64) -> Stop {
        Stop::Bad(LengthError {
            offset: self.offset,
            opcode: self.opcode,
            what,
            claimed,
            available: self.data.len() - self.at,
        })
    }

    /// Skips `n` fixed bytes.
    fn skip(&mut self, n: usize) -> Step<()> {
        self.take(n).map(|_| ())
    }

    fn take(&mut self, n: usize) -> Step<&'a [u8]> {
        let bytes = self.data.get(self.at..self.at + n).ok_or(Stop::Short)?;
        self.at += n;
        Ok(bytes)
    }

    fn uint(&mut self, n: usize) -> Step<u64> {
        let mut v = [0u8; 8];
        v[..n].copy_from_slice(self.take(n)?);
        Ok(u64::from_le_bytes(v))
    }

    /// A length prefix of `n` bytes and that many bytes after it; returns them.
    fn prefixed(&mut self, n: usize, what: &'static str) -> Step<&'a [u8]> {
        let len = self.uint(n)?;
        if len > (self.data.len() - self.at) as u64 {
            return Err(self.bad(what, len));
        }
        self.take(len as usize)
    }

    fn string(&mut self, what: &'static str) -> Step<()> {
        self.prefixed(4, what).map(|_| ())
    }

    /// A map with a 4-byte byte length; `entry` checks one entry inside it.
    fn map(&mut self, what: &'static str, entry: fn(&mut Fields<'a>) -> Step<()>) -> Step<()> {
        let body = self.prefixed(4, what)?;
        let mut inner = Fields {
            data: body,
            at: 0,
            offset: self.offset,
            opcode: self.opcode,
        };
        while inner.at < body.len() {
            entry(&mut inner)?;
        }
        Ok(())
    }
}

fn string_pair(f: &mut Fields) -> Step<()> {
    f.string("a map key")?;
    f.string("a map value")
}

/// The fields of a record of type `op` (the MCAP specification's layouts; only those with
/// length prefixes matter).
fn check_fields(f: &mut Fields, op: u8) -> Step<()> {
    match op {
        // Header: profile, library
        0x01 => {
            f.string("the profile")?;
            f.string("the library")
        }
        // Schema: id, name, encoding, data
        0x03 => {
            f.skip(2)?;
            f.string("the schema name")?;
            f.string("the schema encoding")?;
            f.prefixed(4, "the schema data").map(|_| ())
        }
        // Channel: id, schema id, topic, message encoding, metadata
        0x04 => {
            f.skip(4)?;
            f.string("the topic")?;
            f.string("the message encoding")?;
            f.map("the channel metadata", string_pair)
        }
        // Chunk: times, uncompressed size and CRC, compression, records
        0x06 => {
            f.skip(16)?;
            let uncompressed = f.uint(8)?;
            f.skip(4)?;
            let plain = f.prefixed(4, "the compression")?.is_empty();
            let records = f.prefixed(8, "the chunk's records")?;
            if plain {
                // uncompressed: its records are checked like the file's
                if uncompressed != records.len() as u64 {
                    return Err(f.bad("the uncompressed size", uncompressed));
                }
                let base = f.offset + 9 + (f.at - records.len());
                check_records(records, base).map_err(Stop::Bad)
            } else if uncompressed > 256 * records.len() as u64 + (1 << 20) {
                // no compressor reaches 256:1 on messages; a claim beyond is corruption
                Err(f.bad("the uncompressed size", uncompressed))
            } else {
                Ok(())
            }
        }
        // Message Index: channel id, (time, offset) pairs
        0x07 => {
            f.skip(2)?;
            f.map("the message index", |f| f.skip(16))
        }
        // Chunk Index: times, offset, length, index offsets, index length,
        // compression, sizes
        0x08 => {
            f.skip(32)?;
            f.map("the index offsets", |f| f.skip(10))?;
            f.skip(8)?;
            f.string("the compression")
        }
        // Attachment: times, name, media type, data, CRC
        0x09 => {
            f.skip(16)?;
            f.string("the attachment name")?;
            f.string("the media type")?;
            f.prefixed(8, "the attachment data").map(|_| ())
        }
        // Attachment Index: offset, length, times, size, name, media type
        0x0A => {
            f.skip(40)?;
            f.string("the attachment name")?;
            f.string("the media type")
        }
        // Statistics: counts, times, per-channel counts
        0x0B => {
            f.skip(42)?;
            f.map("the channel message counts", |f| f.skip(10))
        }
        // Metadata: name, map
        0x0C => {
            f.string("the metadata name")?;
            f.map("the metadata", string_pair)
        }
        // Metadata Index: offset, length, name
        0x0D => {
            f.skip(16)?;
            f.string("the metadata name")
        }
        // Footer, Message, Summary Offset, Data End, unknown: no length prefixes
        _ => Ok(()),
    }
}

/// Checks one record's content (`body`, opcode `op`, at byte `offset` of the file). A
/// record too short for its fixed fields is the reader's to report.
fn check_record(op: u8, body: &[u8], offset: usize) -> Result<(), LengthError> {
    let mut f = Fields {
        data: body,
        at: 0,
        offset,
        opcode: op,
    };
    match check_fields(&mut f, op) {
        Ok(()) | Err(Stop::Short) => Ok(()),
        Err(Stop::Bad(e)) => Err(e),
    }
}

/// Checks a sequence of records (a file's after its magic, or a chunk's); `base` is the
/// file offset of `data[0]`.
fn check_records(data: &[u8], base: usize) -> Result<(), LengthError> {
    let mut at = 0;
    while data.len() - at >= 9 {
        let op = data[at];
        if op == 0x89 && data[at..].starts_with(MCAP_MAGIC) {
            return Ok(()); // the closing magic
        }
        let len = u64::from_le_bytes(data[at + 1..at + 9].try_into().expect("8 bytes"));
        let start = at + 9;
        if len > (data.len() - start) as u64 {
            // cut off: the reader reports it without parsing the record
            return Ok(());
        }
        let end = start + len as usize;
        check_record(op, &data[start..end], base + at)?;
        at = end;
    }
    Ok(())
}

/// An MCAP file that did not end as a complete file (a recording cut short: the robot lost
/// power, the disk filled), closed after its last complete message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Recovered {
    /// The complete records, closed as an MCAP file without a summary: every complete
    /// record of the data section (a summary section's records are dropped), and of a chunk
    /// cut off (uncompressed, as rosbag2 and this suite write them) its complete schema,
    /// channel and message records; then a Data End record, a footer that points at no
    /// summary, and the magic.
    pub data: Vec<u8>,
    /// Bytes of the original file that the recovered records came from (from its start).
    pub read_bytes: usize,
}

/// `None` if `data` (starting with the magic) ends as a complete MCAP file (a footer record,
/// then the magic); else what can be read of it.
pub fn recover(data: &[u8]) -> Option<Recovered> {
    let n = MCAP_MAGIC.len();
    // a footer is opcode 0x02, length 20, 20 bytes; the magic follows it
    let footer = data.len().checked_sub(n + 29);
    let whole = footer.is_some_and(|f| {
        f >= n
            && data[f] == 0x02
            && data[f + 1..f + 9] == 20u64.to_le_bytes()
            && data.ends_with(MCAP_MAGIC)
    });
    if whole {
        return None;
    }
    let mut out = data[..n.min(data.len())].to_vec();
    let mut at = n.min(data.len());
    let mut read = at;
    while data.len() - at >= 9 {
        let op = data[at];
        let len = u64::from_le_bytes(data[at + 1..at + 9].try_into().expect("8 bytes"));
        if op == 0x0F || op == 0x02 {
            break; // the data section's end, or a footer without its magic
        }
        if len > (data.len() - at - 9) as u64 {
            // cut off; an uncompressed chunk gives up its complete records
            if op == 0x06 {
                read = salvage_chunk(&data[at..], &mut out).map_or(read, |r| at + r);
            }
            break;
        }
        let end = at + 9 + len as usize;
        out.extend_from_slice(&data[at..end]);
        at = end;
        read = at;
    }
    // Data End (data section CRC 0: not checked), Footer (no summary), the magic
    out.push(0x0F);
    out.extend_from_slice(&4u64.to_le_bytes());
    out.extend_from_slice(&0u32.to_le_bytes());
    out.push(0x02);
    out.extend_from_slice(&20u64.to_le_bytes());
    out.extend_from_slice(&[0u8; 20]);
    out.extend_from_slice(MCAP_MAGIC);
    Some(Recovered {
        data: out,
        read_bytes: read,
    })
}

/// The complete schema, channel and message records of a chunk record cut off (`chunk`
/// starts at its opcode) into `out`; how many bytes of `chunk` they came from. `None` for a
/// compressed chunk or one cut inside its header.
fn salvage_chunk(chunk: &[u8], out: &mut Vec<u8>) -> Option<usize> {
    // opcode, length, start and end time, uncompressed size and CRC
    let mut at = 9 + 16 + 8 + 4;
    let compression = u32::from_le_bytes(chunk.get(at..at + 4)?.try_into().ok()?) as usize;
    if compression != 0 {
        return None;
    }
    at += 4 + 8; // (the records' length, which the cut file no longer has)
    let mut read = None;
    while chunk.len().saturating_sub(at) >= 9 {
        let op = chunk[at];
        let len = u64::from_le_bytes(chunk[at + 1..at + 9].try_into().ok()?);
        if len > (chunk.len() - at - 9) as u64 {
            break;
        }
        let end = at + 9 + len as usize;
        if matches!(op, 0x03..=0x05) {
            out.extend_from_slice(&chunk[at..end]);
        }
        at = end;
        read = Some(at);
    }
    read
}

/// Checks every record of an MCAP file (`data` starts with the magic).
pub fn check(data: &[u8]) -> Result<(), LengthError> {
    let Some(records) = data.get(MCAP_MAGIC.len()..) else {
        return Ok(());
    };
    check_records(records, MCAP_MAGIC.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(op: u8, body: &[u8]) -> Vec<u8> {
        let mut v = vec![op];
        v.extend_from_slice(&(body.len() as u64).to_le_bytes());
        v.extend_from_slice(body);
        v
    }

    fn string(s: &str) -> Vec<u8> {
        let mut v = (s.len() as u32).to_le_bytes().to_vec();
        v.extend_from_slice(s.as_bytes());
        v
    }

    fn file(records: &[Vec<u8>]) -> Vec<u8> {
        let mut v = MCAP_MAGIC.to_vec();
        for r in records {
            v.extend_from_slice(r);
        }
        v.extend_from_slice(MCAP_MAGIC);
        v
    }

    fn channel(topic_len_claim: Option<u32>) -> Vec<u8> {
        let mut body = vec![1, 0, 1, 0];
        let mut topic = string("/joint_states");
        if let Some(c) = topic_len_claim {
            topic[..4].copy_from_slice(&c.to_le_bytes());
        }
        body.extend(topic);
        body.extend(string("cdr"));
        let mut meta = string("offered_qos_profiles");
        meta.extend(string("- history: 1"));
        body.extend((meta.len() as u32).to_le_bytes());
        body.extend(meta);
        record(0x04, &body)
    }

    #[test]
    fn a_sound_file_passes_and_a_string_claiming_too_much_is_named() {
        let header = record(0x01, &[string("ros2"), string("test")].concat());
        assert_eq!(check(&file(&[header.clone(), channel(None)])), Ok(()));
        let e = check(&file(&[header, channel(Some(0x7000_0000))])).unwrap_err();
        assert_eq!(
            (e.opcode, e.what, e.claimed),
            (0x04, "the topic", 0x7000_0000)
        );
        assert!(
            e.to_string().contains("the topic claims 1879048192 bytes"),
            "{e}"
        );
    }

    #[test]
    fn records_inside_an_uncompressed_chunk_are_checked_too() {
        let chunk = |inner: Vec<u8>, size_claim: Option<u64>| {
            let mut body = vec![0u8; 16];
            body.extend(size_claim.unwrap_or(inner.len() as u64).to_le_bytes());
            body.extend([0u8; 4]);
            body.extend(string(""));
            body.extend((inner.len() as u64).to_le_bytes());
            body.extend(inner);
            record(0x06, &body)
        };
        assert_eq!(check(&file(&[chunk(channel(None), None)])), Ok(()));
        let e = check(&file(&[chunk(channel(Some(u32::MAX)), None)])).unwrap_err();
        assert_eq!(e.what, "the topic");
        let e = check(&file(&[chunk(channel(None), Some(1 << 40))])).unwrap_err();
        assert_eq!(e.what, "the uncompressed size");
    }

    #[test]
    fn a_cut_file_keeps_its_complete_records_and_closes_as_mcap() {
        let header = record(0x01, &[string("ros2"), string("test")].concat());
        let message = record(0x05, &[0u8; 30]);
        // an uncompressed chunk with a channel and two messages
        let inner = [channel(None), message.clone(), message.clone()].concat();
        let mut chunk_body = vec![0u8; 16];
        chunk_body.extend((inner.len() as u64).to_le_bytes());
        chunk_body.extend([0u8; 4]);
        chunk_body.extend(string(""));
        chunk_body.extend((inner.len() as u64).to_le_bytes());
        chunk_body.extend(&inner);
        let chunk = record(0x06, &chunk_body);
        let mut whole = MCAP_MAGIC.to_vec();
        whole.extend(&header);
        whole.extend(&chunk);
        let data_end = whole.len();
        whole.extend(record(0x0F, &[0; 4]));
        whole.extend(record(0x02, &[0; 20]));
        whole.extend(MCAP_MAGIC);
        assert_eq!(recover(&whole), None);
        // cut inside the chunk's second message: the channel and the first message are kept
        let chunk_at = MCAP_MAGIC.len() + header.len();
        let inner_at = chunk_at + chunk.len() - inner.len();
        let cut_at = inner_at + channel(None).len() + message.len() + 5;
        let r = recover(&whole[..cut_at]).unwrap();
        assert_eq!(r.read_bytes, inner_at + channel(None).len() + message.len());
        let expect = [&whole[..chunk_at], &channel(None)[..], &message[..]].concat();
        assert!(r.data.starts_with(&expect));
        assert_eq!(recover(&r.data), None, "closed as a whole file");
        // cut after the data section: the summary part is dropped, the data kept
        let r = recover(&whole[..whole.len() - 3]).unwrap();
        assert_eq!(r.read_bytes, data_end);
        // every cut point closes as a whole file
        for n in MCAP_MAGIC.len()..whole.len() {
            let r = recover(&whole[..n]).unwrap();
            assert!(r.read_bytes <= n);
            assert_eq!(recover(&r.data), None, "cut at {n}");
        }
    }

    #[test]
    fn a_file_cut_inside_a_record_is_left_to_the_reader() {
        let f = file(&[channel(None)]);
        for cut in MCAP_MAGIC.len()..f.len() {
            assert_eq!(check(&f[..cut]), Ok(()), "cut at {cut}");
        }
    }
}

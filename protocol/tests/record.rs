//! The `--record` file format: what is written is read back exactly, a truncated tail is
//! reported (not an error), and a foreign file is refused with its name.

use capsule_protocol::record::{read_recording, Direction, RecordError, Recorder};
use capsule_protocol::{encode, Message};

fn temp(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("capsule-protocol-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn records_read_back_exactly_and_truncation_is_reported() {
    let path = temp("session.rec");
    let messages = [
        (Direction::Sent, Message::Initialise),
        (
            Direction::Received,
            Message::Ok {
                request: "initialise".into(),
            },
        ),
        (
            Direction::Sent,
            Message::SolveStep {
                dt: 1e-3,
                positions: vec![[1e-3, 2e-4], [1.1e-3, 0.0]],
                forces: vec![[-1e-6, 0.0], [2e-6, -0.0]],
            },
        ),
    ];
    let mut recorder = Recorder::create(&path).unwrap();
    for (direction, message) in &messages {
        recorder
            .record(*direction, &encode(message).unwrap())
            .unwrap();
    }
    drop(recorder);
    let recording = read_recording(&path).unwrap();
    assert!(!recording.truncated);
    assert_eq!(recording.records.len(), 3);
    for (record, (direction, message)) in recording.records.iter().zip(&messages) {
        assert_eq!(record.direction, *direction);
        assert_eq!(record.frames, encode(message).unwrap());
        assert!(record.time >= 0.0 && record.time < 60.0);
    }
    assert!(recording.records[0].time <= recording.records[2].time);

    // cut the file inside the last record: the first two survive
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() - 5]).unwrap();
    let cut = read_recording(&path).unwrap();
    assert!(cut.truncated);
    assert_eq!(cut.records, recording.records[..2].to_vec());

    std::fs::write(&path, b"not a recording").unwrap();
    let err = read_recording(&path).unwrap_err();
    assert!(matches!(err, RecordError::Magic { .. }));
    assert!(err.to_string().contains("session.rec"));
}

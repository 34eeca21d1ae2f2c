//! The serial link against `wire::serve`: framed replies carry its bytes, and no damaged frame
//! is ever served.

use super::*;
use crate::geometry::{Aabb, Point};
use crate::grid::Grid;
use crate::mixture::{Combination, Mixture};
use crate::polar::PolarComponent;
use crate::wire::{MAX_REPLY_BYTES, encode_request, serve};

/// The worked example of docs/contracts/wire-format.md.
fn example() -> GoalRequest {
    let ws = Aabb::new(Point::new(0.0, 0.0), Point::new(1.0, 0.5)).unwrap();
    let c = PolarComponent::new(Point::new(0.25, 0.25), 0.0, 0.25, 0.0625, 0.0, 4.0).unwrap();
    GoalRequest {
        request_id: 300,
        grid: Grid::new(ws, 4, 2).unwrap(),
        mask: None,
        combination: Combination::from_steps(&[Mixture::from_components(&[c]).unwrap()]).unwrap(),
        top_k: 2,
        min_separation: 0.25,
        with_entropy: true,
    }
}

/// Feeds `bytes` to a device link and collects every frame it sends back.
fn device(link: &mut Link, bytes: &[u8]) -> Vec<Vec<u8>> {
    let mut rx = vec![0u8; MAX_REQUEST_FRAME_BYTES];
    let mut receiver = Receiver::new(&mut rx);
    let mut out = Vec::new();
    for &b in bytes {
        if let Some(got) = receiver.push(b) {
            let mut buf = [0u8; MAX_REPLY_FRAME_BYTES];
            out.push(link.serve(got, &mut buf).unwrap().to_vec());
        }
    }
    out
}

/// Opens and decodes one frame a device sent (its delimiter last).
fn incoming(frame: &[u8]) -> Incoming {
    assert_eq!(frame.last(), Some(&DELIMITER));
    assert!(!frame[..frame.len() - 1].contains(&DELIMITER), "COBS keeps 0 out of a frame");
    let mut f = frame[..frame.len() - 1].to_vec();
    decode_incoming(open(&mut f).unwrap()).unwrap()
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

#[test]
fn the_example_request_frame_is_pinned() {
    let mut buf = [0u8; MAX_REQUEST_FRAME_BYTES];
    let frame = frame_request(&example(), &mut buf).unwrap();
    // COBS code bytes at each zero of the 58 request bytes, then their CRC-32C, then 0x00
    // (docs/contracts/wire-format.md, "The serial link").
    assert_eq!(
        hex(frame),
        "0401ac0201010101010101010103803f0101043f04020301010103803e0103803e010101010103803e01\
         03803d0101010101048040020108803e0140b1cce200"
    );
    let mut payload = [0u8; MAX_REQUEST_BYTES];
    let bytes = encode_request(&example(), &mut payload).unwrap();
    let n = frame.len() - 1;
    assert_eq!(open(&mut frame[..n]).unwrap(), &bytes[..]);
}

#[test]
fn a_report_and_its_request_are_pinned() {
    let mut buf = [0u8; MAX_REPLY_FRAME_BYTES];
    let counters = Counters { frames: 3, served: 1, crc: 1, encoding: 0, too_long: 300 };
    let report = Report { nonce: 0, status: Some(LinkStatus::FrameCrc), counters };
    let f = frame_report(&report, &mut buf).unwrap().to_vec();
    assert_eq!(hex(&f), "02f1053003010107ac02518a686100");
    assert_eq!(incoming(&f), Incoming::Report(report));
    let f = frame_report_request(7, &mut buf).unwrap().to_vec();
    assert_eq!(hex(&f), "07f10730a5937200");
}

#[test]
fn a_framed_request_gets_the_reply_bytes_of_serve() {
    let mut link = Link::new();
    let mut buf = [0u8; MAX_REQUEST_FRAME_BYTES];
    let mut req = example();
    for (id, top_k, entropy) in [(300, 2, true), (0, 0, false), (u32::MAX, 1, false)] {
        (req.request_id, req.top_k, req.with_entropy) = (id, top_k, entropy);
        let frame = frame_request(&req, &mut buf).unwrap().to_vec();
        let sent = device(&mut link, &frame);
        assert_eq!(sent.len(), 1);
        let mut payload = [0u8; MAX_REQUEST_BYTES];
        let mut want = [0u8; MAX_REPLY_BYTES];
        let want = serve(encode_request(&req, &mut payload).unwrap(), &mut want).unwrap();
        let mut f = sent[0][..sent[0].len() - 1].to_vec();
        assert_eq!(open(&mut f).unwrap(), &want[..], "the payload is serve's reply, bit for bit");
    }
    let c = link.counters();
    assert_eq!((c.frames, c.served, c.crc, c.encoding, c.too_long), (3, 3, 0, 0, 0));
}

#[test]
fn broken_messages_in_good_frames_get_serve_s_error_replies() {
    let mut link = Link::new();
    for broken in [&[0x07u8, 0x09][..], &[0x01, 0xac, 0x02][..], &[0x01][..]] {
        let mut buf = [0u8; MAX_REQUEST_FRAME_BYTES];
        let sent = device(&mut link, frame_bytes(broken, &mut buf).unwrap());
        let mut want = [0u8; MAX_REPLY_BYTES];
        let want = serve(broken, &mut want).unwrap();
        let mut f = sent[0][..sent[0].len() - 1].to_vec();
        assert_eq!(open(&mut f).unwrap(), &want[..]);
    }
    assert_eq!(link.counters().served, 3);
}

#[test]
fn no_single_changed_byte_is_served() {
    let mut buf = [0u8; MAX_REQUEST_FRAME_BYTES];
    let frame = frame_request(&example(), &mut buf).unwrap().to_vec();
    let body = frame.len() - 1;
    let mut link = Link::new();
    let mut reports = 0u32;
    for at in 0..body {
        for value in 0..=255u8 {
            if value == frame[at] {
                continue;
            }
            let mut bad = frame.clone();
            bad[at] = value;
            for sent in device(&mut link, &bad) {
                match incoming(&sent) {
                    Incoming::Report(r) => {
                        assert!(r.status.is_some(), "byte {at} = {value:#04x}: {r:?}");
                        reports += 1;
                    }
                    Incoming::Reply(r) => panic!("byte {at} = {value:#04x} was served: {r:?}"),
                }
            }
        }
    }
    let c = link.counters();
    assert_eq!(c.served, 0);
    assert_eq!(c.crc + c.encoding, reports);
    assert!(c.crc > 0 && c.encoding > 0, "{c:?}");
}

#[test]
fn dropped_cut_and_glued_frames_are_reported_and_the_next_is_served() {
    let mut buf = [0u8; MAX_REQUEST_FRAME_BYTES];
    let frame = frame_request(&example(), &mut buf).unwrap().to_vec();
    let body = &frame[..frame.len() - 1];
    let mut link = Link::new();
    // A dropped byte, a frame cut in half (then the sender's delimiter before the next frame),
    // two frames glued together, each followed by a good frame.
    let dropped: Vec<u8> = [&body[..10], &body[11..], &[0]].concat();
    let cut: Vec<u8> = [&body[..body.len() / 2], &[0]].concat();
    let glued: Vec<u8> = [body, body, &[0]].concat();
    for bad in [dropped, cut, glued] {
        let stream = [&bad[..], &frame[..]].concat();
        let sent = device(&mut link, &stream);
        assert_eq!(sent.len(), 2);
        assert!(matches!(incoming(&sent[0]), Incoming::Report(Report { status: Some(_), .. })));
        assert!(matches!(incoming(&sent[1]), Incoming::Reply(r) if r.request_id == 300));
    }
    let c = link.counters();
    assert_eq!((c.frames, c.served, c.crc + c.encoding), (6, 3, 3));
}

#[test]
fn a_long_run_is_too_long_and_empty_frames_are_skipped() {
    let mut rx = [0u8; 16];
    let mut receiver = Receiver::new(&mut rx);
    assert_eq!(receiver.push(0), None);
    assert_eq!(receiver.push(0), None);
    for _ in 0..65_536 {
        assert_eq!(receiver.push(0x55), None);
    }
    assert!(receiver.pending());
    assert_eq!(receiver.push(0), Some(Received::TooLong));
    assert!(!receiver.pending());
    for b in 1..=16u8 {
        assert_eq!(receiver.push(b), None);
    }
    let want: Vec<u8> = (1..=16).collect();
    assert_eq!(receiver.push(0), Some(Received::Frame(&mut want.clone()[..])));

    // The device answers a 64 KB run with one report, then serves the next frame.
    let mut link = Link::new();
    let mut buf = [0u8; MAX_REQUEST_FRAME_BYTES];
    let frame = frame_request(&example(), &mut buf).unwrap().to_vec();
    let stream = [&vec![0x55u8; 65_536][..], &[0], &frame].concat();
    let sent = device(&mut link, &stream);
    assert_eq!(sent.len(), 2);
    let Incoming::Report(r) = incoming(&sent[0]) else { panic!("no report") };
    assert_eq!(r.status, Some(LinkStatus::FrameTooLong));
    assert_eq!(r.counters.too_long, 1);
    assert!(matches!(incoming(&sent[1]), Incoming::Reply(_)));
}

#[test]
fn report_requests_echo_their_nonce_and_boot_reports_say_reset() {
    let mut link = Link::new();
    let mut buf = [0u8; MAX_REPLY_FRAME_BYTES];
    let boot = link.boot_report(&mut buf).unwrap().to_vec();
    let Incoming::Report(b) = incoming(&boot) else { panic!("no report") };
    assert_eq!(
        (b.nonce, b.status, b.counters),
        (0, Some(LinkStatus::DeviceReset), Counters::default())
    );
    let mut req = [0u8; 16];
    let sent = device(&mut link, frame_report_request(0xDEAD_BEEF, &mut req).unwrap());
    let Incoming::Report(r) = incoming(&sent[0]) else { panic!("no report") };
    assert_eq!(
        (r.nonce, r.status, r.counters.frames, r.counters.served),
        (0xDEAD_BEEF, None, 1, 0)
    );
    // A report request with bytes after the nonce is not one.
    let sent = device(&mut link, frame_bytes(&[REPORT_TAG, 1, 2], &mut req).unwrap());
    let Incoming::Report(r) = incoming(&sent[0]) else { panic!("no report") };
    assert_eq!(r.status, Some(LinkStatus::FrameEncoding));
}

#[test]
fn link_statuses_are_the_table_s_serial_rows() {
    let serial: Vec<u8> = crate::status::TABLE
        .iter()
        .filter_map(|r| r.wire)
        .filter(|&b| b >= crate::status::SERIAL_WIRE_BYTES.0)
        .collect();
    let all: Vec<u8> = LinkStatus::ALL.iter().map(|s| s.as_u8()).collect();
    assert_eq!(serial, all);
    assert_eq!(all, [48, 49, 50, 51]);
    for s in LinkStatus::ALL {
        assert_eq!(LinkStatus::from_u8(s.as_u8()), Some(s));
        assert_eq!(s.status().wire_code(), Some(s.as_u8()));
    }
    assert_eq!(LinkStatus::from_u8(47), None);
    assert_eq!(
        decode_incoming(&[REPORT_TAG, 0, 47, 0, 0, 0, 0, 0]),
        Err(WireError::UnknownErrorCode(47))
    );
}

#[test]
fn sizes() {
    assert_eq!(MAX_REQUEST_FRAME_BYTES, 7737 + 7737 / 254 + 2);
    // 211 bytes need no second COBS code byte (one per 254).
    assert_eq!(MAX_REPLY_FRAME_BYTES, 211 + 2);
    let mut buf = [0u8; MAX_REPLY_FRAME_BYTES];
    let c = Counters {
        frames: u32::MAX,
        served: u32::MAX,
        crc: u32::MAX,
        encoding: u32::MAX,
        too_long: u32::MAX,
    };
    let r = Report { nonce: u32::MAX, status: Some(LinkStatus::DeviceReset), counters: c };
    let f = frame_report(&r, &mut buf).unwrap();
    let n = f.len() - 1;
    assert_eq!(open(&mut f[..n]).unwrap().len(), MAX_REPORT_BYTES);
}

#[test]
fn frame_bytes_writes_what_the_postcard_flavors_write() {
    // The device's framing (cobs crate, CRC without a table) against the host's (postcard's
    // Cobs and CrcModifier flavors), on requests of every size the generator makes.
    for i in 0..200u64 {
        let comb = crate::testing::Realistic::new(1 + (i % 8) as usize, 1 + (i % 32) as usize)
            .combination(i)
            .unwrap();
        let mut req = example();
        req.request_id = i as u32;
        req.combination = comb;
        let (mut a, mut b, mut bytes) = (
            [0u8; MAX_REQUEST_FRAME_BYTES],
            [0u8; MAX_REQUEST_FRAME_BYTES],
            [0u8; MAX_REQUEST_BYTES],
        );
        let flavors = frame_request(&req, &mut a).unwrap();
        let bytes = encode_request(&req, &mut bytes).unwrap();
        assert_eq!(frame_bytes(bytes, &mut b).unwrap(), flavors, "request {i}");
    }
    let mut small = [0u8; 8];
    assert_eq!(frame_bytes(&[1; 8], &mut small), Err(WireError::BufferTooSmall));
}

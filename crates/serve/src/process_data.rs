//! Cyclic process data over UDP, for a servo controller on the wire (hardware in the
//! loop), as an EtherCAT process image carries it: the master (the controller) sends
//! one datagram a cycle with its voltages, the twin answers with its encoders, currents
//! and status. Little-endian, fixed size, no allocation per datagram.
//!
//! In (controller → twin), 36 bytes:
//!
//! | offset | type     | field                                                    |
//! |--------|----------|----------------------------------------------------------|
//! | 0      | u32      | magic 0x49505444 ("DTPI")                                |
//! | 4      | u16      | version 1                                                |
//! | 6      | u16      | control word: bit 0 enable, bit 1 reset, bit 2 hold      |
//! | 8      | u32      | sequence number                                          |
//! | 12     | f64 × 3  | motor voltages (V)                                       |
//!
//! Out (twin → controller), 128 bytes:
//!
//! | offset | type     | field                                                    |
//! |--------|----------|----------------------------------------------------------|
//! | 0      | u32      | magic 0x4f505444 ("DTPO")                                |
//! | 4      | u16      | version 1                                                |
//! | 6      | u16      | status word (below)                                      |
//! | 8      | u32      | the sequence number answered                             |
//! | 12     | u16      | ErrorID (0 none, 1 emergency stop, 2 heartbeat, 3 process data timeout, 4 plant fault, 5 lamp) |
//! | 14     | u8       | group state (0 Disabled … 5 ErrorStop, PLCopen's order)  |
//! | 15     | u8       | reserved                                                 |
//! | 16     | u64      | control sample                                           |
//! | 24     | f64      | simulated time (s)                                       |
//! | 32     | i64 × 3  | motor encoder counts                                     |
//! | 56     | i64 × 3  | arm encoder counts (0 when not fitted; status bit 4)     |
//! | 80     | f64 × 3  | motor currents (A)                                       |
//! | 104    | f64 × 3  | the drive's encoder angles (rad, θ below the base plane) |
//!
//! Status word: bit 0 drives on, bit 1 GroupErrorStop, bit 2 the last datagram was
//! refused (bad size, magic, version or a voltage that is not finite: nothing applied),
//! bit 3 lockstep, bit 4 arm encoders fitted.
//!
//! In lockstep each datagram applies its voltages and advances one control sample
//! (unless it holds), then answers with the state after: a master gets what an FMU's
//! doStep gives. On the wall clock the twin steps by itself and holds the last voltages;
//! no datagram for `--process-data-timeout-s` stops the machine (ErrorID 3).

use std::net::UdpSocket;
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Duration;

use delta_twin_core::motion::{GroupCommand, GroupState};
use delta_twin_core::sim::MachineState;

use crate::machine_thread::{MachineLink, Request};

pub const IN_MAGIC: u32 = 0x4950_5444;
pub const OUT_MAGIC: u32 = 0x4f50_5444;
pub const VERSION: u16 = 1;
pub const IN_SIZE: usize = 36;
pub const OUT_SIZE: usize = 128;

/// A controller's datagram, decoded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProcessInput {
    pub enable: bool,
    pub reset: bool,
    pub hold: bool,
    pub sequence: u32,
    pub voltage_v: [f64; 3],
}

fn u16_at(b: &[u8], at: usize) -> u16 {
    u16::from_le_bytes([b[at], b[at + 1]])
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}

fn f64_at(b: &[u8], at: usize) -> f64 {
    let mut x = [0u8; 8];
    x.copy_from_slice(&b[at..at + 8]);
    f64::from_le_bytes(x)
}

/// Decodes an input datagram; None when it is not one (size, magic, version, a voltage
/// that is not finite). Returns the sequence number seen, if any, beside.
pub fn decode(b: &[u8]) -> Result<ProcessInput, Option<u32>> {
    if b.len() != IN_SIZE || u32_at(b, 0) != IN_MAGIC || u16_at(b, 4) != VERSION {
        return Err((b.len() >= 12).then(|| u32_at(b, 8)));
    }
    let control = u16_at(b, 6);
    let voltage_v = [f64_at(b, 12), f64_at(b, 20), f64_at(b, 28)];
    let sequence = u32_at(b, 8);
    if !voltage_v.iter().all(|v| v.is_finite()) {
        return Err(Some(sequence));
    }
    Ok(ProcessInput { enable: control & 1 != 0, reset: control & 2 != 0, hold: control & 4 != 0, sequence, voltage_v })
}

/// Encodes the answer into `out`.
pub fn encode(s: &MachineState, sequence: u32, refused: bool, lockstep: bool, out: &mut [u8; OUT_SIZE]) {
    let mut status = 0u16;
    status |= s.group.drives_on as u16;
    status |= ((s.group.state == GroupState::GroupErrorStop) as u16) << 1;
    status |= (refused as u16) << 2;
    status |= (lockstep as u16) << 3;
    status |= (s.arm_encoder_counts.is_some() as u16) << 4;
    out[0..4].copy_from_slice(&OUT_MAGIC.to_le_bytes());
    out[4..6].copy_from_slice(&VERSION.to_le_bytes());
    out[6..8].copy_from_slice(&status.to_le_bytes());
    out[8..12].copy_from_slice(&sequence.to_le_bytes());
    out[12..14].copy_from_slice(&s.group.error_id.to_le_bytes());
    out[14] = s.group.state.code();
    out[15] = 0;
    out[16..24].copy_from_slice(&s.sample.to_le_bytes());
    out[24..32].copy_from_slice(&s.t_s.to_le_bytes());
    let arm = s.arm_encoder_counts.unwrap_or([0; 3]);
    for i in 0..3 {
        out[32 + 8 * i..40 + 8 * i].copy_from_slice(&s.motor_encoder_counts[i].to_le_bytes());
        out[56 + 8 * i..64 + 8 * i].copy_from_slice(&arm[i].to_le_bytes());
        out[80 + 8 * i..88 + 8 * i].copy_from_slice(&s.outputs.motor[i].current_a.to_le_bytes());
        out[104 + 8 * i..112 + 8 * i].copy_from_slice(&s.outputs.theta_encoder_rad[i].to_le_bytes());
    }
}

/// Serves process data on `socket` until the link stops.
pub fn serve(link: Arc<MachineLink>, socket: UdpSocket) -> std::io::Result<()> {
    socket.set_read_timeout(Some(Duration::from_millis(20)))?;
    let mut datagram = [0u8; 256];
    let mut answer = [0u8; OUT_SIZE];
    let lockstep = link.lockstep;
    while !link.stop.load(Ordering::Relaxed) {
        let (n, from) = match socket.recv_from(&mut datagram) {
            Ok(x) => x,
            Err(e) if matches!(e.kind(), std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut) => continue,
            Err(e) => return Err(e),
        };
        let (sequence, refused) = match decode(&datagram[..n]) {
            Ok(input) => {
                let state = link.state();
                if input.reset && state.group.state == GroupState::GroupErrorStop {
                    let _ = link.ask(Request::Command(GroupCommand::Reset), Duration::from_secs(5));
                }
                if input.enable && link.state().group.state == GroupState::GroupDisabled {
                    let _ = link.ask(Request::Command(GroupCommand::Enable), Duration::from_secs(5));
                }
                let voltages = Request::Voltages { voltage_v: input.voltage_v, sequence: input.sequence };
                if lockstep {
                    let _ = link.ask(voltages, Duration::from_secs(5));
                    if !input.hold {
                        let _ = link.step(1, Duration::from_secs(5));
                    }
                } else {
                    // on the wall clock the loop takes them at its next period
                    link.tell(voltages);
                }
                (input.sequence, false)
            }
            Err(sequence) => (sequence.unwrap_or(0), true),
        };
        encode(&link.state(), sequence, refused, lockstep, &mut answer);
        socket.send_to(&answer, from)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn datagram(control: u16, v: [f64; 3]) -> Vec<u8> {
        let mut b = Vec::new();
        b.extend(IN_MAGIC.to_le_bytes());
        b.extend(VERSION.to_le_bytes());
        b.extend(control.to_le_bytes());
        b.extend(7u32.to_le_bytes());
        v.iter().for_each(|x| b.extend(x.to_le_bytes()));
        b
    }

    #[test]
    fn an_input_datagram_decodes_and_a_bad_one_is_refused_with_its_sequence() {
        let d = decode(&datagram(0b101, [1.0, -2.0, 3.5])).unwrap();
        assert_eq!(d, ProcessInput { enable: true, reset: false, hold: true, sequence: 7, voltage_v: [1.0, -2.0, 3.5] });
        assert_eq!(decode(&datagram(0, [f64::NAN, 0.0, 0.0])), Err(Some(7)));
        let mut short = datagram(0, [0.0; 3]);
        short.pop();
        assert_eq!(decode(&short), Err(Some(7)));
        assert_eq!(decode(&[1, 2, 3]), Err(None));
        let mut wrong = datagram(0, [0.0; 3]);
        wrong[4] = 9;
        assert!(decode(&wrong).is_err());
    }
}

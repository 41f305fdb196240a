//! What a period of the real-time loop allocates: a counting allocator watches this
//! thread while the served machine steps (the physics, the drives, the group's
//! reference, the state it publishes), after a warm-up that sizes every buffer once.
//! Outside the physics engine nothing is allocated; rapier 0.36's step itself allocates
//! a few small blocks per step (its solver's per-step scratch), freed within the step
//! (docs/commissioning.md).

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

use delta_twin_core::config::Scenario;
use delta_twin_core::motion::{BufferMode, GroupCommand, MoveLimits};
use delta_twin_core::sim::{prepare, Machine, MachineSettings};
use nalgebra::Vector3;

struct Counting;

/// Allocations inside rapier's step, and anywhere else.
static IN_RAPIER: AtomicUsize = AtomicUsize::new(0);
static ELSEWHERE: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    static WATCHING: Cell<bool> = const { Cell::new(false) };
}

/// Files an allocation by who made it (the backtrace's own allocations go unwatched).
fn note() {
    if !WATCHING.with(|w| w.get()) {
        return;
    }
    WATCHING.with(|w| w.set(false));
    let trace = std::backtrace::Backtrace::force_capture().to_string();
    let counter = if trace.contains("rapier3d_f64::") { &IN_RAPIER } else { &ELSEWHERE };
    counter.fetch_add(1, Ordering::Relaxed);
    if std::ptr::eq(counter, &ELSEWHERE) {
        eprintln!("an allocation outside rapier:\n{trace}");
    }
    WATCHING.with(|w| w.set(true));
}

// SAFETY: forwards to the system allocator; only counts
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn a_period_allocates_nothing_outside_the_physics_engines_step() {
    let mut s = Scenario::load(&common::root().join("scenarios/commissioning/cleaning_program.toml")).unwrap();
    let model = prepare(&mut s).unwrap();
    let mut machine = Machine::new(&model, &s, "pid", MachineSettings::default(), false).unwrap();
    machine.command(&GroupCommand::Enable).unwrap();
    let limits = MoveLimits::from_mm(200.0, 2000.0, 40000.0).unwrap();
    let to =
        |x: f64, z: f64| GroupCommand::MoveAbsolute { position_m: Vector3::new(x, 0.0, z) * 1e-3, limits, buffer: BufferMode::Buffered };
    machine.command(&to(60.0, -60.0)).unwrap();
    machine.command(&to(-60.0, -60.0)).unwrap();
    // warm-up: the first steps size the solver's and the session's buffers
    for _ in 0..200 {
        machine.step().unwrap();
    }
    let periods = 1500;
    WATCHING.with(|w| w.set(true));
    let mut moved = 0.0f64;
    for _ in 0..periods {
        machine.step().unwrap();
        let state = machine.state();
        moved = moved.max(state.outputs.platform_m[0].abs());
    }
    WATCHING.with(|w| w.set(false));
    let (rapier, elsewhere) = (IN_RAPIER.load(Ordering::Relaxed), ELSEWHERE.load(Ordering::Relaxed));
    eprintln!("{periods} periods: {rapier} allocations inside rapier's step, {elsewhere} elsewhere");
    assert!(moved > 0.05, "the machine moved ({moved} m)");
    assert_eq!(elsewhere, 0, "allocations outside the physics engine");
    // rapier's are a few per step and do not grow with the run
    assert!(rapier <= 8 * periods, "{rapier} allocations in rapier over {periods} periods");
}

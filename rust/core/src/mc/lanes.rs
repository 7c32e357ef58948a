//! The lane driver: a batch worker flies up to four 9-DOF samples at once, each as a
//! stackful coroutine running the unchanged scalar runner (`mission::simulate`) on a
//! `LaneDynamics`, whose RHS suspends the coroutine with its request `(mode, t, y)`. Once
//! every live lane waits on a request, the driver evaluates them together
//! (`dynamics::nine::derivatives_lanes`, bit for bit the scalar evaluation of each) and
//! resumes each with its reply. The driver only changes when an evaluation happens, never its
//! inputs, so each sample's result is the scalar path's exactly.

use std::any::Any;
use std::cell::{Cell, RefCell};
use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::rc::Rc;
use std::sync::Arc;

use corosensei::stack::DefaultStack;
use corosensei::{Coroutine, CoroutineResult, Yielder};
use fragile::Fragile;
use nalgebra::SVector;

use crate::dynamics::cluster::MAX_CANOPIES;
use crate::dynamics::nine::{derivatives_lanes, LaneCall, NineDof};
use crate::dynamics::{
    AirExchange, Dynamics, EnergyBudget, EnergyTerms, Evaluation, EventValues, Loads, Mode,
    Observation, Staging,
};
use crate::error::CoreResult;
use crate::mission::run::check_output_size;
use crate::mission::{simulate, SimOptions, SimResult};
use crate::model::Model;
use crate::state::{nine, State9};

/// Most flights a group flies at once (the AVX2 kernel's width).
pub const MAX_LANES: usize = 4;

/// Each coroutine's stack. A flight's deepest use of it, measured with the default study
/// (`profile_batch ... 2000 1 4` with the size overridden for the measurement), is between
/// 20 and 24 KiB: 24 KiB flew all 2000 samples, 20 KiB overflowed into the guard page (a
/// SIGSEGV, never a silent overwrite). The RHS itself runs on the driver's stack; the
/// runner, the integrator, the event searches and the observation and energy evaluations
/// run here. 256 KiB leaves 10x for scenarios with deeper searches and for a panic's
/// unwinding and message (the panic hook runs on this stack; the panic test passes with
/// RUST_BACKTRACE=full). Pages never touched are never committed, so the rest costs only
/// address space.
const STACK_BYTES: usize = 256 * 1024;

/// What a lane's RHS asks for, and its answer.
type Request = (Mode, f64, State9);
type Reply = (State9, Loads);
type Panic = Box<dyn Any + Send>;

/// Where a lane's flight and the driver exchange an RHS evaluation: the flight leaves its
/// request and suspends, the driver leaves the reply (or the panic its evaluation raised,
/// re-raised inside the flight so that it ends as the scalar flight would) and resumes it.
/// Shared rather than passed through the switch: the values passed by `resume` and `suspend`
/// are copied several times on the way, which cost more than the switch itself. The driver
/// evaluates the requests where they lie (borrowed, while their flights are suspended) and
/// writes each reply in place.
struct Exchange {
    request: RefCell<Request>,
    reply: RefCell<Reply>,
    panic: Cell<Option<Panic>>,
}

/// How a flight ended: its result, or the panic that ended it.
pub type Outcome = std::thread::Result<CoreResult<SimResult>>;

/// A flight's coroutine. Its result is boxed: every resume returns a value the size of the
/// larger of a request and the result, and a `SimResult` is far larger than a request.
type Flight = Coroutine<(), (), Box<CoreResult<SimResult>>, DefaultStack>;

/// The 9-DOF model as one lane's flight sees it: every method is the inner model's, except
/// that an RHS evaluation (`derivative_with_loads`, and `derivative` through it) suspends
/// the flight until the driver answers it.
struct LaneDynamics<'y> {
    inner: &'y NineDof,
    /// The flight's yielder and exchange (Fragile: `Dynamics` must be Sync, and neither is;
    /// they are used only on the thread that runs the coroutine, which never changes).
    link: Fragile<(&'y Yielder<(), ()>, &'y Exchange)>,
}

impl Dynamics<{ nine::N }> for LaneDynamics<'_> {
    const STATE_SCALE: [f64; nine::N] = NineDof::STATE_SCALE;
    const TURN_PAIRS: crate::state::TurnPairs = NineDof::TURN_PAIRS;

    fn model(&self) -> &Model {
        self.inner.model()
    }
    fn initial_state(&self) -> State9 {
        self.inner.initial_state()
    }
    fn state_scale(&self) -> State9 {
        self.inner.state_scale()
    }
    fn evaluate_in<const WANT_OBS: bool, const ROUND: bool>(
        &self,
        mode: &Mode,
        t: f64,
        y: &State9,
    ) -> Evaluation<{ nine::N }> {
        self.inner.evaluate_in::<WANT_OBS, ROUND>(mode, t, y)
    }
    fn evaluate<const WANT_OBS: bool>(
        &self,
        mode: &Mode,
        t: f64,
        y: &State9,
    ) -> Evaluation<{ nine::N }> {
        self.inner.evaluate::<WANT_OBS>(mode, t, y)
    }
    fn derivative_with_loads(&self, mode: &Mode, t: f64, y: &State9) -> (State9, Loads) {
        #[cfg(test)]
        test_hook::in_flight(self.inner, t);
        let (yielder, exchange) = *self.link.get();
        *exchange.request.borrow_mut() = (*mode, t, *y);
        yielder.suspend(());
        if let Some(panic) = exchange.panic.take() {
            resume_unwind(panic);
        }
        *exchange.reply.borrow()
    }
    fn derivative(&self, mode: &Mode, t: f64, y: &State9) -> State9 {
        self.derivative_with_loads(mode, t, y).0
    }
    fn observe(&self, mode: &Mode, t: f64, y: &State9) -> Observation {
        self.inner.observe(mode, t, y)
    }
    fn event_values(&self, mode: &Mode, y: &State9) -> EventValues {
        self.inner.event_values(mode, y)
    }
    fn riser_slack_m(&self, mode: &Mode, y: &State9, out: &mut [f64; MAX_CANOPIES]) -> usize {
        self.inner.riser_slack_m(mode, y, out)
    }
    fn watched_values(&self, mode: &Mode, y: &State9, air_data: bool) -> EventValues {
        self.inner.watched_values(mode, y, air_data)
    }
    fn live_len(&self, mode: &Mode) -> usize {
        self.inner.live_len(mode)
    }
    fn body_pitch_rad(&self, y: &State9) -> Option<f64> {
        self.inner.body_pitch_rad(y)
    }
}

impl Staging<{ nine::N }> for LaneDynamics<'_> {
    fn line_stretch(&self, mode: &Mode, y: &State9, stage: usize) -> Result<State9, String> {
        self.inner.line_stretch(mode, y, stage)
    }
    fn deploy(&self, mode: &Mode, y: &State9, stage: usize) -> Option<State9> {
        self.inner.deploy(mode, y, stage)
    }
    fn release(&self, y: &State9) -> State9 {
        self.inner.release(y)
    }
}

impl EnergyBudget<{ nine::N }> for LaneDynamics<'_> {
    fn energy(&self, mode: &Mode, t: f64, y: &State9) -> EnergyTerms {
        self.inner.energy(mode, t, y)
    }
    fn air_exchange(&self, mode: &Mode, t: f64, y: &State9) -> AirExchange {
        self.inner.air_exchange(mode, t, y)
    }
}

/// One live lane: its flight, suspended on `request`, and the caller's `tag` for its row.
struct Lane<T> {
    tag: T,
    dynamics: Arc<NineDof>,
    exchange: Rc<Exchange>,
    flight: Flight,
}

/// A worker's group of lanes and its spare coroutine stacks (at most one per lane: they are
/// reused from flight to flight, never freed until the worker is done).
pub struct Group<T> {
    width: usize,
    lanes: Vec<Lane<T>>,
    spare: Vec<DefaultStack>,
}

impl<T> Group<T> {
    /// A group of `width` lanes (1..=[`MAX_LANES`]).
    pub fn new(width: usize) -> Self {
        let width = width.clamp(1, MAX_LANES);
        Group {
            width,
            lanes: Vec::with_capacity(width),
            spare: Vec::with_capacity(width),
        }
    }

    pub fn is_full(&self) -> bool {
        self.lanes.len() >= self.width
    }

    pub fn is_empty(&self) -> bool {
        self.lanes.is_empty()
    }

    /// Starts flying `model` in a new lane (the group must not be full), up to its first RHS
    /// call. Returns `tag` with the outcome if the flight ended before any (or if no stack
    /// could be had: then it is flown here, on the scalar path, with the same result).
    pub fn start(&mut self, tag: T, model: Model, opts: &SimOptions) -> Option<(T, Outcome)> {
        debug_assert!(!self.is_full());
        let mut ended = None;
        let dynamics = Arc::new(NineDof::new(model));
        let stack = match self.spare.pop() {
            Some(s) => s,
            None => match DefaultStack::new(STACK_BYTES) {
                Ok(s) => s,
                Err(_) => {
                    let flown = catch_unwind(AssertUnwindSafe(|| fly(&dynamics, opts, None)));
                    return Some((tag, flown));
                }
            },
        };
        // Until its first request the exchange holds a placeholder.
        let exchange = Rc::new(Exchange {
            request: RefCell::new((Mode::at_release(&dynamics.model), 0.0, SVector::zeros())),
            reply: RefCell::new((SVector::zeros(), Loads::default())),
            panic: Cell::new(None),
        });
        let (inner, shared, opts) = (Arc::clone(&dynamics), Rc::clone(&exchange), *opts);
        let flight = Coroutine::with_stack(stack, move |yielder: &Yielder<(), ()>, ()| {
            Box::new(fly(&inner, &opts, Some((yielder, &shared))))
        });
        self.lanes.push(Lane {
            tag,
            dynamics,
            exchange,
            flight,
        });
        self.resume(self.lanes.len() - 1, &mut |tag, outcome| {
            ended = Some((tag, outcome))
        });
        ended
    }

    /// Evaluates every lane's request together and resumes each with its reply; `done`
    /// receives the tag and outcome of each flight that ended (its lane is freed).
    pub fn step(&mut self, mut done: impl FnMut(T, Outcome)) {
        if self.lanes.is_empty() {
            return;
        }
        self.evaluate();
        // Backwards, so that a lane freed by `swap_remove` is replaced by one already resumed.
        for i in (0..self.lanes.len()).rev() {
            self.resume(i, &mut done);
        }
    }

    /// Answers the lanes' requests: the group's evaluation, or, if it panicked, each lane's
    /// own (so that a panic is the sample's that raised it, as on the scalar path).
    fn evaluate(&mut self) {
        let lanes = &self.lanes;
        let n = lanes.len();
        let requests: [std::cell::Ref<'_, Request>; MAX_LANES] =
            std::array::from_fn(|i| lanes[i.min(n - 1)].exchange.request.borrow());
        let calls: [LaneCall<'_>; MAX_LANES] = std::array::from_fn(|i| {
            let (mode, t, y) = &*requests[i];
            LaneCall {
                dynamics: &lanes[i.min(n - 1)].dynamics,
                mode,
                t: *t,
                y,
            }
        });
        let together = catch_unwind(AssertUnwindSafe(|| {
            #[cfg(test)]
            test_hook::in_kernel(&calls[..n]);
            derivatives_lanes(&calls[..n], |j, dy, loads| {
                *lanes[j].exchange.reply.borrow_mut() = (dy, loads);
            });
        }));
        if together.is_err() {
            // Each lane's own evaluation, so that a panic is the sample's that raised it.
            for (lane, c) in lanes.iter().zip(&calls) {
                match catch_unwind(AssertUnwindSafe(|| {
                    c.dynamics.derivative_with_loads(c.mode, c.t, c.y)
                })) {
                    Ok(reply) => *lane.exchange.reply.borrow_mut() = reply,
                    Err(panic) => lane.exchange.panic.set(Some(panic)),
                }
            }
        }
    }

    /// Resumes lane i's flight with its reply: it stays (suspended on its next request), or it
    /// ended, and its lane is freed (`swap_remove`), its stack put back and `done` called.
    fn resume(&mut self, i: usize, done: &mut impl FnMut(T, Outcome)) {
        let lane = &mut self.lanes[i];
        // A panic inside the flight comes out of `resume` (the coroutine is then done).
        let outcome = match catch_unwind(AssertUnwindSafe(|| lane.flight.resume(()))) {
            Ok(CoroutineResult::Yield(())) => return,
            Ok(CoroutineResult::Return(result)) => Ok(*result),
            Err(panic) => Err(panic),
        };
        let lane = self.lanes.swap_remove(i);
        self.spare.push(lane.flight.into_stack());
        done(lane.tag, outcome);
    }
}

/// A 9-DOF flight as `mission::run::fly_model` flies it, on the lane's dynamics (or, with no
/// yielder, on the model itself).
fn fly(
    dynamics: &NineDof,
    opts: &SimOptions,
    link: Option<(&Yielder<(), ()>, &Exchange)>,
) -> CoreResult<SimResult> {
    check_output_size(dynamics.model.t_max_s, opts.output)?;
    match link {
        Some(link) => simulate(
            &LaneDynamics {
                inner: dynamics,
                link: Fragile::new(link),
            },
            opts,
        ),
        None => simulate(dynamics, opts),
    }
}

#[cfg(test)]
#[path = "lanes_tests.rs"]
mod tests;

/// Test-only ways to make a flight's RHS panic, inside the flight (a model whose
/// `end.t_max_s` is [`PANIC_IN_FLIGHT`]) or inside the group's evaluation
/// ([`PANIC_IN_KERNEL`]), once past 5 s of flight.
#[cfg(test)]
pub(crate) mod test_hook {
    use super::*;

    pub const PANIC_IN_FLIGHT: f64 = 119.25;
    pub const PANIC_IN_KERNEL: f64 = 119.75;

    pub fn in_flight(d: &NineDof, t: f64) {
        if d.model.t_max_s == PANIC_IN_FLIGHT && t > 5.0 {
            panic!("test panic in flight at t = {t}");
        }
    }

    pub fn in_kernel(calls: &[LaneCall<'_>]) {
        if calls
            .iter()
            .any(|c| c.dynamics.model.t_max_s == PANIC_IN_KERNEL && c.t > 5.0)
        {
            panic!("test panic in the group's evaluation");
        }
    }
}

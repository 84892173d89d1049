//! Delayed measurements: a bounded ring of past filter states, inputs and measurements.
//!
//! A measurement taken at tick `j` that arrives at tick `k ≥ j` (its latency `k − j` ticks)
//! belongs to the state at `j`. The ring keeps, for each of the last `capacity` ticks, the
//! prior state (before that tick's updates), the measurements taken at that tick, and the input
//! applied over the step that followed. A late measurement is stored in the slot of its own
//! tick, and the filter is recomputed from there: that tick's updates (in sensor order), one
//! propagation with the stored input, the next tick's updates, … up to the present. This is
//! the exact filter for the delayed data (the same result as if every measurement had arrived
//! at once), whatever the order of arrival, at the cost of re-propagating over the latency.
//!
//! The ring is allocated once (`Delayed::new`); nothing allocates afterwards. A measurement
//! older than the ring is dropped (and counted).

/// The filter model a [`Delayed`] ring drives.
pub(crate) trait Model {
    /// Mean and covariance.
    type State: Copy + std::fmt::Debug;
    /// What drives one propagation step (inputs and the step length).
    type Input: Copy + std::fmt::Debug;
    /// One measurement of one sensor.
    type Meas: Copy + std::fmt::Debug;

    /// Which of the [`SLOTS`] sensor slots `m` belongs to.
    fn slot(m: &Self::Meas) -> usize;
    /// Advance `x` over one step under `u`.
    fn propagate(&self, x: &mut Self::State, u: &Self::Input);
    /// Update `x` with `m`; the normalized innovation squared and its degrees of freedom, or
    /// `None` when the update was skipped.
    fn update(&self, x: &mut Self::State, m: &Self::Meas) -> Option<(f64, usize)>;
    /// A first state from a measurement taken at `tick`, when there is none yet (`None`: not
    /// enough data yet; the model may keep `m` for a later initialization).
    fn init(&mut self, m: &Self::Meas, tick: u64) -> Option<Self::State>;
}

/// Sensor slots per tick.
pub(crate) const SLOTS: usize = 2;

/// The normalized innovation of one update.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Innovation {
    /// The sensor slot of the model.
    pub slot: usize,
    /// The tick the measurement was taken at.
    pub sample_tick: u64,
    /// `yᵀ S⁻¹ y`.
    pub nis: f64,
    /// `dim y`.
    pub dof: usize,
}

#[derive(Debug)]
struct Entry<M: Model> {
    tick: u64,
    prior: Option<M::State>,
    input: Option<M::Input>,
    /// Each with a flag: not yet applied once (its innovation not yet reported).
    meas: [Option<(M::Meas, bool)>; SLOTS],
}

impl<M: Model> Clone for Entry<M> {
    fn clone(&self) -> Self {
        Self {
            tick: self.tick,
            prior: self.prior,
            input: self.input,
            meas: self.meas,
        }
    }
}

/// A filter model with its ring of the recent past.
#[derive(Debug, Clone)]
pub(crate) struct Delayed<M: Model> {
    pub(crate) model: M,
    ring: Vec<Entry<M>>,
    now: u64,
    /// The state at `now` with every measurement known so far.
    current: Option<M::State>,
    /// The state at the last [`Delayed::resolve`], and its tick.
    posterior: Option<(u64, M::State)>,
    /// The oldest tick that received a measurement since the last [`Delayed::resolve`].
    dirty: Option<u64>,
    /// The innovations of the measurements first applied by the last resolve.
    innovations: [Option<Innovation>; SLOTS],
    /// Measurements dropped because they were older than the ring.
    pub(crate) too_old: u64,
    /// `current` is the prior of `now` (no resolve since the last advance), so a resolve
    /// from `now` may update it in place instead of starting from a copy of the ring's.
    current_is_prior: bool,
}

impl<M: Model> Delayed<M> {
    /// A ring of `capacity ≥ 1` ticks (the longest latency in ticks, plus one).
    pub(crate) fn new(model: M, capacity: usize) -> Self {
        let empty = Entry {
            tick: 0,
            prior: None,
            input: None,
            meas: [None; SLOTS],
        };
        Self {
            model,
            ring: vec![empty; capacity.max(1)],
            now: 0,
            current: None,
            posterior: None,
            dirty: None,
            innovations: [None; SLOTS],
            too_old: 0,
            current_is_prior: true,
        }
    }

    fn index(&self, tick: u64) -> usize {
        (tick % self.ring.len() as u64) as usize
    }

    /// The current tick.
    pub(crate) fn now(&self) -> u64 {
        self.now
    }

    /// The state at now with every measurement known so far (`None`: not initialized).
    pub(crate) fn current(&self) -> Option<&M::State> {
        self.current.as_ref()
    }

    /// The state at the tick of the last [`Delayed::resolve`] (the estimate of that tick,
    /// which later propagation does not change), with that tick.
    pub(crate) fn posterior(&self) -> Option<(u64, &M::State)> {
        self.posterior.as_ref().map(|(k, x)| (*k, x))
    }

    /// The innovations of the measurements the last [`Delayed::resolve`] applied first.
    pub(crate) fn innovations(&self) -> impl Iterator<Item = &Innovation> {
        self.innovations.iter().flatten()
    }

    /// Store a measurement taken `age_ticks` before now. Returns `false` if it is older than
    /// the ring (dropped).
    pub(crate) fn add(&mut self, m: M::Meas, age_ticks: u64) -> bool {
        if age_ticks >= self.ring.len() as u64 || age_ticks > self.now {
            self.too_old += 1;
            return false;
        }
        let tick = self.now - age_ticks;
        let i = self.index(tick);
        debug_assert_eq!(self.ring[i].tick, tick);
        self.ring[i].meas[M::slot(&m)] = Some((m, true));
        self.dirty = Some(self.dirty.map_or(tick, |d| d.min(tick)));
        true
    }

    /// Recompute the posterior from the oldest tick that received a measurement.
    pub(crate) fn resolve(&mut self) {
        self.innovations = [None; SLOTS];
        let Some(from) = self.dirty.take() else {
            self.set_posterior();
            return;
        };
        if from == self.now && self.current_is_prior {
            // Every measurement is of now: the updates of this tick, on `current` itself.
            let i = self.index(from);
            self.current_is_prior = false;
            let ring = &mut self.ring[i];
            Self::apply_tick(
                &mut self.model,
                ring,
                &mut self.innovations,
                from,
                &mut self.current,
            );
            self.set_posterior();
            return;
        }
        self.current_is_prior = false;
        let mut x = self.ring[self.index(from)].prior;
        let mut tick = from;
        loop {
            let i = self.index(tick);
            self.ring[i].prior = x;
            Self::apply_tick(
                &mut self.model,
                &mut self.ring[i],
                &mut self.innovations,
                tick,
                &mut x,
            );
            if tick == self.now {
                break;
            }
            if let (Some(state), Some(u)) = (x.as_mut(), self.ring[i].input.as_ref()) {
                self.model.propagate(state, u);
            }
            tick += 1;
        }
        self.current = x;
        self.set_posterior();
    }

    /// The posterior is the current state, at now: copied into place (a state is a few
    /// kilobytes, and building the `Option` first would copy it twice).
    fn set_posterior(&mut self) {
        match (&mut self.posterior, &self.current) {
            (Some((tick, p)), Some(x)) => {
                *tick = self.now;
                *p = *x;
            }
            (posterior, current) => *posterior = current.map(|x| (self.now, x)),
        }
    }

    /// The updates of `entry` (tick `tick`) on `x`, in sensor order.
    fn apply_tick(
        model: &mut M,
        entry: &mut Entry<M>,
        innovations: &mut [Option<Innovation>; SLOTS],
        tick: u64,
        x: &mut Option<M::State>,
    ) {
        for s in 0..SLOTS {
            let Some((m, fresh)) = entry.meas[s] else {
                continue;
            };
            match x.as_mut() {
                None => *x = model.init(&m, tick),
                Some(state) => {
                    if let Some((nis, dof)) = model.update(state, &m) {
                        if fresh {
                            innovations[s] = Some(Innovation {
                                slot: s,
                                sample_tick: tick,
                                nis,
                                dof,
                            });
                        }
                    }
                }
            }
            entry.meas[s] = Some((m, false));
        }
    }

    /// Hold `u` over the step from now to the next tick, and advance.
    pub(crate) fn advance(&mut self, u: M::Input) {
        let i = self.index(self.now);
        self.ring[i].input = Some(u);
        if let Some(state) = self.current.as_mut() {
            self.model.propagate(state, &u);
        }
        self.now += 1;
        let j = self.index(self.now);
        let e = &mut self.ring[j];
        e.tick = self.now;
        e.prior = self.current;
        e.input = None;
        e.meas = [None; SLOTS];
        self.current_is_prior = true;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A scalar random walk `x_{k+1} = x_k + u`, measured directly with unit variance.
    #[derive(Debug, Clone, Copy)]
    struct Walk;

    impl Model for Walk {
        type State = (f64, f64);
        type Input = f64;
        type Meas = (usize, f64);

        fn slot(m: &Self::Meas) -> usize {
            m.0
        }
        fn propagate(&self, x: &mut Self::State, u: &f64) {
            x.0 += u;
            x.1 += 0.1;
        }
        fn update(&self, x: &mut Self::State, m: &Self::Meas) -> Option<(f64, usize)> {
            let s = x.1 + 1.0;
            let y = m.1 - x.0;
            let k = x.1 / s;
            x.0 += k * y;
            x.1 *= 1.0 - k;
            Some((y * y / s, 1))
        }
        fn init(&mut self, m: &Self::Meas, _tick: u64) -> Option<Self::State> {
            Some((m.1, 1.0))
        }
    }

    /// Delayed arrivals, in any order, give the filter of the same data arriving on time.
    #[test]
    fn late_measurements_give_the_on_time_filter() {
        let inputs = [0.3, -0.1, 0.2, 0.5, -0.4, 0.1, 0.0, 0.2, 0.0, 0.0, 0.0, 0.0];
        let z = [1.0, 1.2, 1.1, 1.6, 2.1, 1.5, 1.7, 1.6];
        // On time: measurement j at tick j.
        let mut on_time = Delayed::new(Walk, 1);
        // Late: measurement j arrives 3 ticks late, or 4 when j is even (so that odd ones
        // overtake even ones), in slot j % 2.
        let mut late = Delayed::new(Walk, 6);
        for (k, u) in inputs.iter().enumerate() {
            if k < z.len() {
                on_time.add((0, z[k]), 0);
            }
            on_time.resolve();
            on_time.advance(*u);
            for (j, zj) in z.iter().enumerate() {
                let delay = 3 + (j % 2 == 0) as usize;
                if j + delay == k {
                    assert!(late.add((j % 2, *zj), delay as u64));
                }
            }
            late.resolve();
            late.advance(*u);
        }
        let a = on_time.current().unwrap();
        let b = late.current().unwrap();
        assert!(
            (a.0 - b.0).abs() < 1e-12 && (a.1 - b.1).abs() < 1e-12,
            "{a:?} {b:?}"
        );
        assert_eq!(late.too_old, 0);
        // Beyond the ring: dropped.
        assert!(!late.add((0, 0.0), 6));
        assert_eq!(late.too_old, 1);
    }
}

//! The control tick: per ADC sample the feature chain and the tick schedule; on a tick the
//! EMG monitor, the network step on the latest feature frame and touch state, Eq. 19
//! targets, rate limit and clamp (on the Cortex-M4 kernels where they apply), and the four
//! joint-target frames handed to the bus (the state table of the module docs of
//! [`super`]).

use myogrip_shared::joints::{JOINT_COUNT, TOUCH_COUNT};
use myogrip_shared::network::NetworkError;
use myogrip_shared::protocol::{self, JointAngles, Message};

use super::tx::{FLUSH_ATTEMPTS, transmit_counted};
use super::{ActiveFault, BusHealth, CanBus, Controller, FaultSet, ModelFlash, Watchdog, safety};
use crate::kernels::{self, DspLayer};

impl<B, F, W> Controller<B, F, W>
where
    B: CanBus + BusHealth,
    F: ModelFlash,
    W: Watchdog,
{
    /// One ADC sample (one value per ADC channel, 14-bit counts). Runs the feature chain
    /// and the tick schedule; on a tick, the control step. Returns whether it ticked.
    #[inline]
    pub fn on_sample(&mut self, sample: &[i16], now_us: u64) -> bool {
        self.counters.samples = self.counters.samples.wrapping_add(1);
        if let Some(active) = self.active.as_mut()
            && active.extractor.push_sums(sample)
        {
            self.counters.feature_frames = self.counters.feature_frames.wrapping_add(1);
        }
        let Some(schedule) = self.schedule.as_mut() else {
            return false;
        };
        if !schedule.on_sample() {
            return false;
        }
        self.features_and_tick(sample, now_us);
        true
    }

    /// The tick of [`Controller::on_sample`], kept out of line so that the sample path
    /// (every sample) is not compiled around the tick's registers and stack.
    #[inline(never)]
    fn features_and_tick(&mut self, sample: &[i16], now_us: u64) {
        // The frame is scaled here, once per tick, not in every window's sample.
        if let Some(active) = self.active.as_mut() {
            active.extractor.update_frame();
        }
        self.tick(sample, now_us);
    }

    fn tick(&mut self, sample: &[i16], now_us: u64) {
        self.counters.ticks = self.counters.ticks.wrapping_add(1);
        self.last_tick_us = now_us;
        self.update_targets(sample);
        self.send_targets();
    }

    /// Queues this tick's four joint-target frames and flushes, as `queue` then `flush`
    /// would, but hands them to the port directly while the queue stays empty (the usual
    /// case), with the same transmit attempts in the same order and the same counts.
    pub(super) fn send_targets(&mut self) {
        let targets = self.targets.0;
        // Encoded here, where the message kind is known, so the encoder folds to it.
        let mut frames = JointAngles::split(&targets)
            .into_iter()
            .filter_map(|group| protocol::encode::<B::Frame>(&Message::JointTargets(group)));
        let mut attempts = FLUSH_ATTEMPTS;
        while self.tx.is_empty() && attempts > 0 {
            // The queue would hold this frame and the rest, this one first.
            let Some(frame) = frames.next() else {
                return;
            };
            attempts -= 1;
            match transmit_counted(&mut self.bus, &mut self.counters, &frame) {
                Ok(None) => {}
                Ok(Some(replaced)) => {
                    for rest in frames {
                        self.queue_frame(rest);
                    }
                    let _ = self.tx.push_back(replaced);
                    self.flush_attempts(attempts);
                    return;
                }
                Err(()) => {
                    self.queue_frame(frame);
                    for rest in frames {
                        self.queue_frame(rest);
                    }
                    return;
                }
            }
        }
        for frame in frames {
            self.queue_frame(frame);
        }
        self.flush_attempts(attempts);
    }

    /// Sets this tick's targets (the state table of the module docs).
    fn update_targets(&mut self, sample: &[i16]) {
        if let Some(targets) = self.next_targets(sample) {
            self.targets.0 = targets;
        }
    }

    /// The targets of this tick, `None` where they are left as they are: a hold, or the
    /// network's when the targets kernel has already written them in place.
    fn next_targets(&mut self, sample: &[i16]) -> Option<[i16; JOINT_COUNT]> {
        let mut faults = self.faults;
        if let Some(a) = self.active.as_mut() {
            a.emg
                .check(a.extractor.latest_iemg_sums(), sample, &mut faults);
        }
        self.faults = faults;
        if faults.intersects(FaultSet::HAND_SILENT) {
            let mut held = self.measured;
            safety::clamp_targets(&mut held);
            return Some(held);
        }
        let Some(a) = self.active.as_mut() else {
            let open = &safety::OPEN_POSTURE_CDEG;
            return Some(safety::rate_limit(&self.targets.0, open, self.step_limit));
        };
        // A download is not a hold: the running model controls the hand meanwhile.
        if faults.intersects(FaultSet::HOLD) {
            return None;
        }
        // Inputs: the features (0 past the frame), then the touch bits; written straight
        // into the network's input slots. A model whose input count differs is refused as
        // the step would refuse it.
        let channels = a.channels;
        let frame = a.extractor.latest_frame();
        let touch = self.touch;
        let fill = |slots: &mut [i16]| {
            let (features, touched) = slots.split_at_mut(channels.min(slots.len()));
            let mut frame = frame.iter();
            for slot in features {
                *slot = frame.next().copied().unwrap_or(0);
            }
            // Bit i of the mask is touch input i: ACT_ONE (1 << 14) or 0.
            let input = |i: usize| ((u32::from(touch) << 14 >> i) & 1 << 14) as i16;
            if let Ok(touched) = <&mut [i16; TOUCH_COUNT]>::try_from(&mut *touched) {
                *touched = core::array::from_fn(input);
            } else {
                for (i, slot) in touched.iter_mut().enumerate() {
                    *slot = input(i);
                }
            }
        };
        let step = if channels + TOUCH_COUNT == usize::from(a.net.topology().inputs) {
            a.net
                .step_with_inputs(&DspLayer, &self.packed.0, &mut a.state, fill)
        } else {
            Err(NetworkError::InputLengthMismatch {
                expected: usize::from(a.net.topology().inputs),
                actual: channels + TOUCH_COUNT,
            })
        };
        let Ok(outputs) = step else {
            self.counters.network_errors = self.counters.network_errors.saturating_add(1);
            self.faults.set(ActiveFault::NetworkStep, true);
            return None;
        };
        match <&[i16; JOINT_COUNT]>::try_from(outputs) {
            Ok(y) => kernels::limit_targets(&mut self.targets, y, self.step_limit),
            Err(_) => {
                let mut y = [0i16; JOINT_COUNT];
                for (dst, src) in y.iter_mut().zip(outputs) {
                    *dst = *src;
                }
                kernels::limit_targets(&mut self.targets, &y, self.step_limit);
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controller::sim::{SimBus, SimFlash, SimWatchdog};
    use crate::controller::{Controller, DeviceConfig};
    use myogrip_shared::protocol::{FaultReason, NodeState, decode};

    const MODEL: &[u8] = include_bytes!("../../../../shared/vectors/model.myogrip");

    #[test]
    fn a_failing_network_step_is_a_fault_that_holds() {
        let mut dev = Controller::new(
            SimBus::new(),
            SimFlash::<16384, 8, 2048>::new(),
            SimWatchdog::default(),
            DeviceConfig::PAPER,
            0,
        );
        dev.provision(MODEL).unwrap();
        // A corrupted RAM copy: an input count the network does not take.
        if let Some(a) = dev.active.as_mut() {
            a.channels += 1;
        }
        let rate = dev.config().rate;
        let mut n = 1;
        while dev.counters().ticks < 3 {
            let now = myogrip_shared::emg::sample_time_us(rate, n);
            dev.on_sample(&[100, -80, 40], now);
            n += 1;
        }
        let held = *dev.targets();
        assert!(dev.faults().contains(ActiveFault::NetworkStep));
        assert_eq!(
            dev.counters().network_errors,
            1,
            "held after the first failure"
        );
        assert_eq!(dev.state(), NodeState::SafeHold);
        assert_eq!(*dev.targets(), held);
        dev.poll(myogrip_shared::emg::sample_time_us(rate, n));
        let reported = core::iter::from_fn(|| dev.bus_mut().pop_sent()).any(|f| {
            matches!(decode(&f), Ok(Message::ControllerFault(f)) if f.reason == FaultReason::NetworkStepFailed)
        });
        assert!(reported);
    }
}

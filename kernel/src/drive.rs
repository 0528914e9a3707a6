//! Outputs: the laser enable pin and the steering pins.
//!
//! Generic over the `embedded-hal` 1.0 traits [`OutputPin`] and
//! [`SetDutyCycle`], so the same driver runs on a Raspberry Pi (through
//! `rppal` in the app) and on a microcontroller HAL. Two steering layouts:
//!
//! * [`PinSteering`]: one pin per decision (forward / left / right / stop),
//!   exactly one high at a time. A change lowers every pin first and then
//!   raises the new one (break before make), so two directions are never
//!   asserted together, not even for a moment.
//! * [`PwmSteering`]: a PWM pair, one duty cycle per motor (differential
//!   drive). Stop is 0 % on both.
//!
//! ## Faults
//! Pin writes are fallible. When a write fails the driver does not leave the
//! outputs half changed: it drives everything it still can to the safe state
//! (direction pins low and the stop pin high, or both duty cycles 0) and
//! returns a [`DriveError`] naming the output that failed.
//! [`Outputs::safe`] (laser off and stop) tries every output even when one
//! of them fails, and reports the first failure.

use crate::decide::Decision;
use embedded_hal::digital::OutputPin;
use embedded_hal::pwm::SetDutyCycle;

/// One output line of the driver.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum Output {
    /// The laser enable pin.
    Laser,
    /// The `forward` steering pin.
    Forward,
    /// The `left` steering pin.
    Left,
    /// The `right` steering pin.
    Right,
    /// The `stop` steering pin.
    Stop,
    /// The left motor's PWM channel.
    LeftMotor,
    /// The right motor's PWM channel.
    RightMotor,
}

impl Output {
    /// The name used in configuration files and error lines.
    pub const fn as_str(&self) -> &'static str {
        match self {
            Output::Laser => "laser",
            Output::Forward => "forward",
            Output::Left => "left",
            Output::Right => "right",
            Output::Stop => "stop",
            Output::LeftMotor => "left-motor",
            Output::RightMotor => "right-motor",
        }
    }
}

/// A pin or PWM write failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct DriveError {
    /// The output whose write failed (the first one, when several did).
    pub output: Output,
}

impl core::fmt::Display for DriveError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "writing the {} output failed", self.output.as_str())
    }
}

impl core::error::Error for DriveError {}

/// Something that turns a [`Decision`] into motion.
pub trait Steer {
    /// Drives the outputs for `decision`. On error the outputs are left in
    /// the safe (stopped) state as far as they can be.
    fn steer(&mut self, decision: Decision) -> Result<(), DriveError>;
}

/// Something that switches the laser.
pub trait LaserSwitch {
    /// Turns the laser on or off.
    fn set_laser(&mut self, on: bool) -> Result<(), DriveError>;
}

/// No steering outputs (JSON only).
#[derive(Clone, Copy, Debug, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct NoSteering;

impl Steer for NoSteering {
    fn steer(&mut self, _: Decision) -> Result<(), DriveError> {
        Ok(())
    }
}

/// No laser pin (the laser is always on, wired to power).
#[derive(Clone, Copy, Debug, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct NoLaser;

impl LaserSwitch for NoLaser {
    fn set_laser(&mut self, _: bool) -> Result<(), DriveError> {
        Ok(())
    }
}

/// A pin that is not connected: writes succeed and do nothing. Use it for
/// the steering pins a robot does not have (e.g. no `stop` pin: stop is
/// "every direction pin low").
#[derive(Clone, Copy, Debug, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct NoPin;

impl embedded_hal::digital::ErrorType for NoPin {
    type Error = core::convert::Infallible;
}

impl OutputPin for NoPin {
    fn set_low(&mut self) -> Result<(), Self::Error> {
        Ok(())
    }
    fn set_high(&mut self) -> Result<(), Self::Error> {
        Ok(())
    }
}

/// The laser enable pin, active high.
#[derive(Debug)]
pub struct Laser<P> {
    pin: P,
    on: bool,
}

impl<P: OutputPin> Laser<P> {
    /// Takes the pin and turns the laser off.
    pub fn new(pin: P) -> Result<Self, DriveError> {
        let mut l = Laser { pin, on: false };
        l.set_laser(false)?;
        Ok(l)
    }

    /// Whether the laser was last switched on (successfully).
    pub fn is_on(&self) -> bool {
        self.on
    }

    /// Gives the pin back.
    pub fn release(self) -> P {
        self.pin
    }
}

impl<P: OutputPin> LaserSwitch for Laser<P> {
    fn set_laser(&mut self, on: bool) -> Result<(), DriveError> {
        let r = if on {
            self.pin.set_high()
        } else {
            self.pin.set_low()
        };
        // A failed write leaves the state unknown: call it on, so that the
        // next `off` is not skipped by anyone trusting `is_on`.
        self.on = on || r.is_err();
        r.map_err(|_| DriveError {
            output: Output::Laser,
        })
    }
}

/// One pin per decision, exactly one high (see the module docs).
#[derive(Debug)]
pub struct PinSteering<F, L, R, S> {
    forward: F,
    left: L,
    right: R,
    stop: S,
    state: Option<Decision>,
}

impl<F, L, R, S> PinSteering<F, L, R, S>
where
    F: OutputPin,
    L: OutputPin,
    R: OutputPin,
    S: OutputPin,
{
    /// Takes the four pins (use [`NoPin`] for the missing ones) and drives
    /// them to `stop`.
    pub fn new(forward: F, left: L, right: R, stop: S) -> Result<Self, DriveError> {
        let mut s = PinSteering {
            forward,
            left,
            right,
            stop,
            state: None,
        };
        s.steer(Decision::Stop)?;
        Ok(s)
    }

    /// The decision the pins show, `None` after a failed write.
    pub fn state(&self) -> Option<Decision> {
        self.state
    }

    /// Gives the pins back.
    pub fn release(self) -> (F, L, R, S) {
        (self.forward, self.left, self.right, self.stop)
    }

    fn write(&mut self, which: Decision, high: bool) -> Result<(), DriveError> {
        fn put<P: OutputPin>(p: &mut P, high: bool, output: Output) -> Result<(), DriveError> {
            let r = if high { p.set_high() } else { p.set_low() };
            r.map_err(|_| DriveError { output })
        }
        match which {
            Decision::Forward => put(&mut self.forward, high, Output::Forward),
            Decision::Left => put(&mut self.left, high, Output::Left),
            Decision::Right => put(&mut self.right, high, Output::Right),
            Decision::Stop => put(&mut self.stop, high, Output::Stop),
        }
    }

    /// Best effort to the safe state: every direction pin low, stop high.
    fn force_stop(&mut self) {
        for d in [Decision::Forward, Decision::Left, Decision::Right] {
            let _ = self.write(d, false);
        }
        let _ = self.write(Decision::Stop, true);
    }

    fn apply(&mut self, decision: Decision) -> Result<(), DriveError> {
        const ALL: [Decision; 4] = [
            Decision::Forward,
            Decision::Left,
            Decision::Right,
            Decision::Stop,
        ];
        // Break before make: lower every other pin, then raise ours.
        for d in ALL {
            if d != decision {
                self.write(d, false)?;
            }
        }
        self.write(decision, true)
    }
}

impl<F, L, R, S> Steer for PinSteering<F, L, R, S>
where
    F: OutputPin,
    L: OutputPin,
    R: OutputPin,
    S: OutputPin,
{
    fn steer(&mut self, decision: Decision) -> Result<(), DriveError> {
        match self.apply(decision) {
            Ok(()) => {
                self.state = Some(decision);
                Ok(())
            }
            Err(e) => {
                self.state = None;
                self.force_stop();
                Err(e)
            }
        }
    }
}

/// Motor speeds of a differential drive, percent of full duty.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Speeds {
    /// Both motors when going forward.
    pub cruise: u8,
    /// The motor on the inside of a turn (the outer one runs at `cruise`).
    pub turn_inner: u8,
}

impl Default for Speeds {
    fn default() -> Self {
        Speeds {
            cruise: 60,
            turn_inner: 20,
        }
    }
}

/// A PWM pair, one duty cycle per motor (see the module docs).
#[derive(Debug)]
pub struct PwmSteering<A, B> {
    left: A,
    right: B,
    speeds: Speeds,
    state: Option<Decision>,
}

impl<A: SetDutyCycle, B: SetDutyCycle> PwmSteering<A, B> {
    /// Takes the left and right motor channels and stops both. Percentages
    /// above 100 are taken as 100.
    pub fn new(left: A, right: B, speeds: Speeds) -> Result<Self, DriveError> {
        let speeds = Speeds {
            cruise: speeds.cruise.min(100),
            turn_inner: speeds.turn_inner.min(100),
        };
        let mut s = PwmSteering {
            left,
            right,
            speeds,
            state: None,
        };
        s.steer(Decision::Stop)?;
        Ok(s)
    }

    /// The (left, right) duty cycles, percent, for a decision.
    pub fn duties(&self, d: Decision) -> (u8, u8) {
        let Speeds { cruise, turn_inner } = self.speeds;
        match d {
            Decision::Forward => (cruise, cruise),
            Decision::Left => (turn_inner, cruise),
            Decision::Right => (cruise, turn_inner),
            Decision::Stop => (0, 0),
        }
    }

    /// The decision the channels show, `None` after a failed write.
    pub fn state(&self) -> Option<Decision> {
        self.state
    }

    /// Gives the channels back.
    pub fn release(self) -> (A, B) {
        (self.left, self.right)
    }
}

impl<A: SetDutyCycle, B: SetDutyCycle> Steer for PwmSteering<A, B> {
    fn steer(&mut self, decision: Decision) -> Result<(), DriveError> {
        let (l, r) = self.duties(decision);
        let res = self
            .left
            .set_duty_cycle_percent(l)
            .map_err(|_| DriveError {
                output: Output::LeftMotor,
            })
            .and_then(|()| {
                self.right
                    .set_duty_cycle_percent(r)
                    .map_err(|_| DriveError {
                        output: Output::RightMotor,
                    })
            });
        match res {
            Ok(()) => self.state = Some(decision),
            Err(_) => {
                self.state = None;
                let _ = self.left.set_duty_cycle_fully_off();
                let _ = self.right.set_duty_cycle_fully_off();
            }
        }
        res
    }
}

/// The laser and the steering together, with the safe state in one place.
#[derive(Debug)]
pub struct Outputs<S, L> {
    /// The steering outputs.
    pub steering: S,
    /// The laser switch.
    pub laser: L,
}

impl<S: Steer, L: LaserSwitch> Outputs<S, L> {
    /// Both outputs, untouched.
    pub fn new(steering: S, laser: L) -> Self {
        Outputs { steering, laser }
    }

    /// Steers for `decision`. When the steering fails the laser is turned
    /// off too (the hardware is not doing what it is told) and the error is
    /// returned.
    pub fn apply(&mut self, decision: Decision) -> Result<(), DriveError> {
        self.steering.steer(decision).inspect_err(|_| {
            let _ = self.laser.set_laser(false);
        })
    }

    /// The safe state: steering stopped and laser off. Both are tried even
    /// when the first fails; the first failure is returned.
    pub fn safe(&mut self) -> Result<(), DriveError> {
        let s = self.steering.steer(Decision::Stop);
        let l = self.laser.set_laser(false);
        s.and(l)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::cell::RefCell;
    use heapless::Vec;

    type Log = RefCell<Vec<(u8, bool), 128>>;

    /// A pin that logs its writes as (id, level) and fails when told to.
    #[derive(Debug)]
    struct MockPin<'a> {
        id: u8,
        log: &'a Log,
        fail: &'a core::cell::Cell<bool>,
    }

    #[derive(Debug)]
    struct MockError;
    impl embedded_hal::digital::Error for MockError {
        fn kind(&self) -> embedded_hal::digital::ErrorKind {
            embedded_hal::digital::ErrorKind::Other
        }
    }
    impl embedded_hal::pwm::Error for MockError {
        fn kind(&self) -> embedded_hal::pwm::ErrorKind {
            embedded_hal::pwm::ErrorKind::Other
        }
    }

    impl embedded_hal::digital::ErrorType for MockPin<'_> {
        type Error = MockError;
    }
    impl OutputPin for MockPin<'_> {
        fn set_low(&mut self) -> Result<(), MockError> {
            self.put(false)
        }
        fn set_high(&mut self) -> Result<(), MockError> {
            self.put(true)
        }
    }
    impl MockPin<'_> {
        fn put(&mut self, v: bool) -> Result<(), MockError> {
            if self.fail.get() {
                return Err(MockError);
            }
            self.log.borrow_mut().push((self.id, v)).unwrap();
            Ok(())
        }
    }

    /// A PWM channel with max duty 1000 that logs (id, duty).
    #[derive(Debug)]
    struct MockPwm<'a> {
        id: u8,
        log: &'a RefCell<Vec<(u8, u16), 64>>,
        fail: &'a core::cell::Cell<bool>,
    }
    impl embedded_hal::pwm::ErrorType for MockPwm<'_> {
        type Error = MockError;
    }
    impl SetDutyCycle for MockPwm<'_> {
        fn max_duty_cycle(&self) -> u16 {
            1000
        }
        fn set_duty_cycle(&mut self, duty: u16) -> Result<(), MockError> {
            if self.fail.get() {
                return Err(MockError);
            }
            self.log.borrow_mut().push((self.id, duty)).unwrap();
            Ok(())
        }
    }

    /// Levels of pins 0..4 after replaying the log.
    fn levels(log: &Log) -> [bool; 4] {
        let mut l = [false; 4];
        for &(id, v) in log.borrow().iter() {
            l[id as usize] = v;
        }
        l
    }

    /// Replays the log and checks that at most one pin is ever high.
    fn never_two_high(log: &Log) -> bool {
        let mut l = [false; 4];
        for &(id, v) in log.borrow().iter() {
            l[id as usize] = v;
            if l.iter().filter(|&&h| h).count() > 1 {
                return false;
            }
        }
        true
    }

    #[test]
    fn one_pin_per_decision_break_before_make() {
        let log = Log::default();
        let ok = core::cell::Cell::new(false);
        let pin = |id| MockPin {
            id,
            log: &log,
            fail: &ok,
        };
        let mut s = PinSteering::new(pin(0), pin(1), pin(2), pin(3)).unwrap();
        assert_eq!(levels(&log), [false, false, false, true]);
        assert_eq!(s.state(), Some(Decision::Stop));
        for (d, want) in [
            (Decision::Forward, [true, false, false, false]),
            (Decision::Left, [false, true, false, false]),
            (Decision::Right, [false, false, true, false]),
            (Decision::Forward, [true, false, false, false]),
            (Decision::Stop, [false, false, false, true]),
        ] {
            s.steer(d).unwrap();
            assert_eq!(levels(&log), want, "{d}");
            assert_eq!(s.state(), Some(d));
        }
        assert!(never_two_high(&log));
    }

    #[test]
    fn a_failing_direction_pin_leaves_the_others_stopped() {
        let log = Log::default();
        let ok = core::cell::Cell::new(false);
        let bad = core::cell::Cell::new(false);
        let mut s = PinSteering::new(
            MockPin {
                id: 0,
                log: &log,
                fail: &ok,
            },
            MockPin {
                id: 1,
                log: &log,
                fail: &bad,
            },
            MockPin {
                id: 2,
                log: &log,
                fail: &ok,
            },
            MockPin {
                id: 3,
                log: &log,
                fail: &ok,
            },
        )
        .unwrap();
        s.steer(Decision::Forward).unwrap();
        bad.set(true);
        // The left pin fails while turning left: forward must not stay high.
        let e = s.steer(Decision::Left).unwrap_err();
        assert_eq!(e.output, Output::Left);
        assert_eq!(s.state(), None);
        let l = levels(&log);
        assert!(!l[0] && !l[2] && l[3], "{l:?}");
        // Turning right still works (left is written low and fails) → error.
        assert_eq!(s.steer(Decision::Right).unwrap_err().output, Output::Left);
        assert!(levels(&log)[3] && !levels(&log)[2]);
        bad.set(false);
        s.steer(Decision::Right).unwrap();
        assert_eq!(levels(&log), [false, false, true, false]);
    }

    #[test]
    fn a_failing_stop_pin_still_lowers_every_direction() {
        let log = Log::default();
        let ok = core::cell::Cell::new(false);
        let bad = core::cell::Cell::new(false);
        let p = |id, fail| MockPin {
            id,
            log: &log,
            fail,
        };
        let mut s = PinSteering::new(p(0, &ok), p(1, &ok), p(2, &ok), p(3, &bad)).unwrap();
        s.steer(Decision::Right).unwrap();
        bad.set(true);
        assert_eq!(s.steer(Decision::Stop).unwrap_err().output, Output::Stop);
        assert_eq!(&levels(&log)[..3], &[false, false, false]);
    }

    #[test]
    fn construction_fails_on_a_dead_pin() {
        let log = Log::default();
        let bad = core::cell::Cell::new(true);
        let p = |id| MockPin {
            id,
            log: &log,
            fail: &bad,
        };
        assert_eq!(
            PinSteering::new(p(0), p(1), p(2), p(3)).unwrap_err().output,
            Output::Forward
        );
        assert_eq!(Laser::new(p(0)).unwrap_err().output, Output::Laser);
    }

    #[test]
    fn missing_pins_are_fine() {
        let log = Log::default();
        let ok = core::cell::Cell::new(false);
        let p = |id| MockPin {
            id,
            log: &log,
            fail: &ok,
        };
        let mut s = PinSteering::new(p(0), p(1), p(2), NoPin).unwrap();
        s.steer(Decision::Left).unwrap();
        s.steer(Decision::Stop).unwrap();
        assert_eq!(&levels(&log)[..3], &[false, false, false]);
    }

    #[test]
    fn pwm_pair_duties_and_fault() {
        let log = RefCell::new(Vec::<(u8, u16), 64>::new());
        let ok = core::cell::Cell::new(false);
        let bad = core::cell::Cell::new(false);
        let mut s = PwmSteering::new(
            MockPwm {
                id: 0,
                log: &log,
                fail: &ok,
            },
            MockPwm {
                id: 1,
                log: &log,
                fail: &bad,
            },
            Speeds {
                cruise: 60,
                turn_inner: 20,
            },
        )
        .unwrap();
        let last = |log: &RefCell<Vec<(u8, u16), 64>>| {
            let mut d = [u16::MAX; 2];
            for &(id, v) in log.borrow().iter() {
                d[id as usize] = v;
            }
            d
        };
        assert_eq!(last(&log), [0, 0]);
        s.steer(Decision::Forward).unwrap();
        assert_eq!(last(&log), [600, 600]);
        s.steer(Decision::Left).unwrap();
        assert_eq!(last(&log), [200, 600]);
        s.steer(Decision::Right).unwrap();
        assert_eq!(last(&log), [600, 200]);
        bad.set(true);
        assert_eq!(
            s.steer(Decision::Forward).unwrap_err().output,
            Output::RightMotor
        );
        // The left motor, which had just been set to cruise, is off again.
        assert_eq!(last(&log)[0], 0);
        assert_eq!(s.state(), None);
    }

    #[test]
    fn safe_state_tries_every_output() {
        let log = Log::default();
        let ok = core::cell::Cell::new(false);
        let bad = core::cell::Cell::new(false);
        let p = |id, fail| MockPin {
            id,
            log: &log,
            fail,
        };
        let steering = PinSteering::new(p(0, &ok), p(1, &ok), p(2, &ok), p(3, &bad)).unwrap();
        let mut laser = Laser::new(p(1, &ok)).unwrap();
        laser.set_laser(true).unwrap();
        // Use pin id 1 for the laser only in this test: check it through
        // `is_on` rather than the shared level table.
        let mut out = Outputs::new(steering, laser);
        out.apply(Decision::Forward).unwrap();
        assert!(out.laser.is_on());
        bad.set(true);
        // Stop pin broken: the laser still goes off, the error names stop.
        assert_eq!(out.safe().unwrap_err().output, Output::Stop);
        assert!(!out.laser.is_on());
        assert!(!levels(&log)[0]);
    }

    #[test]
    fn a_steering_fault_turns_the_laser_off() {
        let log = Log::default();
        let ok = core::cell::Cell::new(false);
        let bad = core::cell::Cell::new(false);
        let p = |id, fail| MockPin {
            id,
            log: &log,
            fail,
        };
        let steering = PinSteering::new(p(0, &bad), p(1, &ok), p(2, &ok), p(3, &ok)).unwrap();
        let mut laser = Laser::new(p(2, &ok)).unwrap();
        laser.set_laser(true).unwrap();
        let mut out = Outputs::new(steering, laser);
        bad.set(true);
        assert_eq!(
            out.apply(Decision::Forward).unwrap_err().output,
            Output::Forward
        );
        assert!(!out.laser.is_on());
        // A laser whose pin fails counts as possibly on.
        let lbad = core::cell::Cell::new(false);
        let mut l = Laser::new(p(0, &lbad)).unwrap();
        assert!(!l.is_on());
        lbad.set(true);
        assert_eq!(l.set_laser(false).unwrap_err().output, Output::Laser);
        assert!(l.is_on());
    }
}

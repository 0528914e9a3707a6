//! GPIO through `rppal`, adapted to the kernel's `embedded-hal` drivers
//! ([`laserline_kernel::drive`]). Without pin options nothing here runs and
//! no GPIO is touched.
//!
//! `--gpio-mock DIR` puts every pin in a file instead (`DIR/<BCM>` holding
//! `0` or `1`, or a PWM pin's duty in per mille), through the same drivers:
//! so the pins can be watched where there is no Pi (tests, the VM).

use anyhow::{anyhow, bail, Result};
use clap::Args;
use laserline_kernel::decide::Decision;
use laserline_kernel::drive::{
    DriveError, Laser, LaserSwitch, NoLaser, NoPin, NoSteering, PinSteering, PwmSteering, Speeds,
    Steer,
};

/// Output pins (BCM numbers). Usually given in the `--config` file.
#[derive(Args, Debug, Clone, Default)]
pub struct PinArgs {
    /// Laser enable pin (high = on).
    #[arg(long, value_name = "BCM")]
    pub laser_pin: Option<u8>,
    /// Steering pin raised for `forward` (one pin per decision).
    #[arg(long, value_name = "BCM")]
    pub forward_pin: Option<u8>,
    /// Steering pin raised for `left`.
    #[arg(long, value_name = "BCM")]
    pub left_pin: Option<u8>,
    /// Steering pin raised for `right`.
    #[arg(long, value_name = "BCM")]
    pub right_pin: Option<u8>,
    /// Steering pin raised for `stop` (optional: without it, stop is every
    /// direction pin low).
    #[arg(long, value_name = "BCM")]
    pub stop_pin: Option<u8>,
    /// Left motor PWM pin (software PWM), instead of direction pins.
    #[arg(long, value_name = "BCM")]
    pub pwm_left: Option<u8>,
    /// Right motor PWM pin (software PWM).
    #[arg(long, value_name = "BCM")]
    pub pwm_right: Option<u8>,
    /// PWM frequency, Hz.
    #[arg(long, default_value_t = 1000.0)]
    pub pwm_frequency: f64,
    /// PWM duty when going forward, percent.
    #[arg(long, default_value_t = 60)]
    pub cruise: u8,
    /// PWM duty of the inner motor in a turn, percent.
    #[arg(long, default_value_t = 20)]
    pub turn: u8,
    /// Testing without a Pi: each pin is the file DIR/<BCM> holding 0 or 1
    /// (a PWM pin: its duty in per mille) instead of a GPIO line.
    #[arg(long, value_name = "DIR")]
    pub gpio_mock: Option<std::path::PathBuf>,
}

/// The pin layout asked for, checked before any pin is touched.
#[derive(Debug, PartialEq, Eq)]
pub enum Layout {
    None,
    Pins {
        forward: u8,
        left: u8,
        right: u8,
        stop: Option<u8>,
    },
    Pwm {
        left: u8,
        right: u8,
    },
}

impl PinArgs {
    /// Checks numbers, duplicates and combinations.
    pub fn layout(&self) -> Result<Layout> {
        let named = [
            ("laser-pin", self.laser_pin),
            ("forward-pin", self.forward_pin),
            ("left-pin", self.left_pin),
            ("right-pin", self.right_pin),
            ("stop-pin", self.stop_pin),
            ("pwm-left", self.pwm_left),
            ("pwm-right", self.pwm_right),
        ];
        let mut seen: Vec<(&str, u8)> = Vec::new();
        for (name, pin) in named {
            let Some(p) = pin else { continue };
            if p > 27 {
                bail!("--{name} {p}: BCM GPIO numbers on the Raspberry Pi header are 0..=27");
            }
            if let Some((other, _)) = seen.iter().find(|(_, q)| *q == p) {
                bail!("--{name} {p}: pin {p} is already given as --{other}; each output needs its own pin");
            }
            seen.push((name, p));
        }
        if self.cruise > 100 || self.turn > 100 {
            bail!(
                "--cruise {} / --turn {}: duty cycles are percent, 0..=100",
                self.cruise,
                self.turn
            );
        }
        if !(self.pwm_frequency.is_finite()
            && self.pwm_frequency > 0.0
            && self.pwm_frequency <= 100_000.0)
        {
            bail!(
                "--pwm-frequency {}: must be in (0, 100000] Hz",
                self.pwm_frequency
            );
        }
        let dirs = [self.forward_pin, self.left_pin, self.right_pin];
        let pwm = [self.pwm_left, self.pwm_right];
        let any_dir = dirs.iter().any(Option::is_some) || self.stop_pin.is_some();
        let any_pwm = pwm.iter().any(Option::is_some);
        match (any_dir, any_pwm) {
            (true, true) => bail!("--pwm-left/--pwm-right and direction pins (--forward-pin ...) exclude each other; give one layout"),
            (false, false) => Ok(Layout::None),
            (true, false) => match dirs {
                [Some(forward), Some(left), Some(right)] => Ok(Layout::Pins {
                    forward,
                    left,
                    right,
                    stop: self.stop_pin,
                }),
                _ => bail!("direction pins: give all of --forward-pin, --left-pin and --right-pin (--stop-pin is optional)"),
            },
            (false, true) => match pwm {
                [Some(left), Some(right)] => Ok(Layout::Pwm { left, right }),
                _ => bail!("PWM steering: give both --pwm-left and --pwm-right"),
            },
        }
    }
}

/// Steering behind a box, so the run loop has one type.
pub struct DynSteer(pub Box<dyn Steer + Send>);
impl Steer for DynSteer {
    fn steer(&mut self, d: Decision) -> Result<(), DriveError> {
        self.0.steer(d)
    }
}

/// The laser switch behind a box.
pub struct DynLaser(pub Box<dyn LaserSwitch + Send>);
impl LaserSwitch for DynLaser {
    fn set_laser(&mut self, on: bool) -> Result<(), DriveError> {
        self.0.set_laser(on)
    }
}

/// Software PWM on an `rppal` pin as an `embedded-hal` [`SetDutyCycle`].
///
/// [`SetDutyCycle`]: embedded_hal::pwm::SetDutyCycle
pub struct SoftPwm {
    pin: rppal::gpio::OutputPin,
    frequency: f64,
}

#[derive(Debug)]
pub struct PwmError;
impl embedded_hal::pwm::Error for PwmError {
    fn kind(&self) -> embedded_hal::pwm::ErrorKind {
        embedded_hal::pwm::ErrorKind::Other
    }
}
impl embedded_hal::pwm::ErrorType for SoftPwm {
    type Error = PwmError;
}
impl embedded_hal::pwm::SetDutyCycle for SoftPwm {
    fn max_duty_cycle(&self) -> u16 {
        1000
    }
    fn set_duty_cycle(&mut self, duty: u16) -> Result<(), PwmError> {
        if duty == 0 {
            self.pin.clear_pwm().map_err(|_| PwmError)?;
            self.pin.set_low();
            return Ok(());
        }
        let d = (duty.min(1000) as f64) / 1000.0;
        self.pin
            .set_pwm_frequency(self.frequency, d)
            .map_err(|_| PwmError)
    }
}

fn take(gpio: &rppal::gpio::Gpio, pin: u8, role: &str) -> Result<rppal::gpio::OutputPin> {
    let p = gpio.get(pin).map_err(|e| match e {
        rppal::gpio::Error::PinUsed(_) => anyhow!(
            "--{role} {pin}: GPIO {pin} is already in use (by this program or another); free it or choose another pin"
        ),
        rppal::gpio::Error::PinNotAvailable(_) => {
            anyhow!("--{role} {pin}: GPIO {pin} does not exist on this board")
        }
        e => anyhow!("--{role} {pin}: {e}"),
    })?;
    let mut out = p.into_output_low();
    // Keep driving low after we exit rather than floating back to an input
    // (a floating enable line may switch a laser or a motor driver on).
    out.set_reset_on_drop(false);
    Ok(out)
}

/// A pin that is a file holding `0` or `1` (`--gpio-mock`); as a PWM
/// channel it holds the duty in per mille.
pub struct FilePin {
    path: std::path::PathBuf,
}

#[derive(Debug)]
pub struct FilePinError;
impl embedded_hal::digital::Error for FilePinError {
    fn kind(&self) -> embedded_hal::digital::ErrorKind {
        embedded_hal::digital::ErrorKind::Other
    }
}
impl embedded_hal::pwm::Error for FilePinError {
    fn kind(&self) -> embedded_hal::pwm::ErrorKind {
        embedded_hal::pwm::ErrorKind::Other
    }
}

impl FilePin {
    fn write(&self, v: &str) -> Result<(), FilePinError> {
        std::fs::write(&self.path, v).map_err(|_| FilePinError)
    }

    /// Takes pin `pin` in `dir`, driven low (as a real pin is when taken).
    fn take(dir: &std::path::Path, pin: u8, role: &str) -> Result<FilePin> {
        let f = FilePin {
            path: dir.join(pin.to_string()),
        };
        f.write("0")
            .map_err(|_| anyhow!("--{role} {pin}: cannot write {}", f.path.display()))?;
        Ok(f)
    }
}
impl embedded_hal::digital::ErrorType for FilePin {
    type Error = FilePinError;
}
impl embedded_hal::digital::OutputPin for FilePin {
    fn set_low(&mut self) -> Result<(), FilePinError> {
        self.write("0")
    }
    fn set_high(&mut self) -> Result<(), FilePinError> {
        self.write("1")
    }
}
impl embedded_hal::pwm::ErrorType for FilePin {
    type Error = FilePinError;
}
impl embedded_hal::pwm::SetDutyCycle for FilePin {
    fn max_duty_cycle(&self) -> u16 {
        1000
    }
    fn set_duty_cycle(&mut self, duty: u16) -> Result<(), FilePinError> {
        self.write(&duty.min(1000).to_string())
    }
}

/// Opens the pins the options name; `(NoSteering, NoLaser)` when none.
pub fn open(p: &PinArgs) -> Result<(DynSteer, DynLaser)> {
    let layout = p.layout()?;
    if layout == Layout::None && p.laser_pin.is_none() {
        return Ok((DynSteer(Box::new(NoSteering)), DynLaser(Box::new(NoLaser))));
    }
    if let Some(dir) = &p.gpio_mock {
        if !dir.is_dir() {
            bail!("--gpio-mock {}: not a folder", dir.display());
        }
        return drivers(
            p,
            layout,
            |n, role| FilePin::take(dir, n, role),
            |n, role| FilePin::take(dir, n, role),
        );
    }
    let gpio = rppal::gpio::Gpio::new().map_err(|e| {
        anyhow!(
            "GPIO: cannot open the Raspberry Pi GPIO ({e}); this needs /dev/gpiomem on a Pi (add the user to the `gpio` group), or leave out the pin options"
        )
    })?;
    drivers(
        p,
        layout,
        |n, role| take(&gpio, n, role),
        |n, role| {
            Ok(SoftPwm {
                pin: take(&gpio, n, role)?,
                frequency: p.pwm_frequency,
            })
        },
    )
}

/// The kernel's drivers over whatever pins `pin` and `pwm` take.
fn drivers<P, W>(
    p: &PinArgs,
    layout: Layout,
    mut pin: impl FnMut(u8, &str) -> Result<P>,
    mut pwm: impl FnMut(u8, &str) -> Result<W>,
) -> Result<(DynSteer, DynLaser)>
where
    P: embedded_hal::digital::OutputPin + Send + 'static,
    W: embedded_hal::pwm::SetDutyCycle + Send + 'static,
{
    let drive_err = |e: DriveError| anyhow!("GPIO: {e}");
    let laser: DynLaser = match p.laser_pin {
        Some(n) => DynLaser(Box::new(
            Laser::new(pin(n, "laser-pin")?).map_err(drive_err)?,
        )),
        None => DynLaser(Box::new(NoLaser)),
    };
    let steer: DynSteer = match layout {
        Layout::None => DynSteer(Box::new(NoSteering)),
        Layout::Pins {
            forward,
            left,
            right,
            stop,
        } => {
            let f = pin(forward, "forward-pin")?;
            let l = pin(left, "left-pin")?;
            let r = pin(right, "right-pin")?;
            match stop {
                Some(s) => {
                    let s = pin(s, "stop-pin")?;
                    DynSteer(Box::new(PinSteering::new(f, l, r, s).map_err(drive_err)?))
                }
                None => DynSteer(Box::new(
                    PinSteering::new(f, l, r, NoPin).map_err(drive_err)?,
                )),
            }
        }
        Layout::Pwm { left, right } => {
            let l = pwm(left, "pwm-left")?;
            let r = pwm(right, "pwm-right")?;
            let speeds = Speeds {
                cruise: p.cruise,
                turn_inner: p.turn,
            };
            DynSteer(Box::new(PwmSteering::new(l, r, speeds).map_err(drive_err)?))
        }
    };
    Ok((steer, laser))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layouts_are_checked_before_any_pin_is_touched() {
        let mut p = PinArgs {
            pwm_frequency: 1000.0,
            cruise: 60,
            turn: 20,
            ..PinArgs::default()
        };
        assert_eq!(p.layout().unwrap(), Layout::None);
        p.forward_pin = Some(5);
        assert!(p.layout().unwrap_err().to_string().contains("--left-pin"));
        p.left_pin = Some(6);
        p.right_pin = Some(5);
        let e = p.layout().unwrap_err().to_string();
        assert!(
            e.contains("--right-pin 5") && e.contains("--forward-pin"),
            "{e}"
        );
        p.right_pin = Some(13);
        assert_eq!(
            p.layout().unwrap(),
            Layout::Pins {
                forward: 5,
                left: 6,
                right: 13,
                stop: None
            }
        );
        p.pwm_left = Some(12);
        assert!(p.layout().unwrap_err().to_string().contains("exclude"));
        let q = PinArgs {
            laser_pin: Some(40),
            ..p.clone()
        };
        assert!(q
            .layout()
            .unwrap_err()
            .to_string()
            .contains("--laser-pin 40"));
    }

    #[test]
    fn mock_pins_are_files_driven_by_the_kernel_drivers() {
        use laserline_kernel::drive::Outputs;
        let dir = tempfile::tempdir().unwrap();
        let p = PinArgs {
            laser_pin: Some(17),
            forward_pin: Some(5),
            left_pin: Some(6),
            right_pin: Some(13),
            stop_pin: Some(19),
            pwm_frequency: 1000.0,
            gpio_mock: Some(dir.path().to_path_buf()),
            ..PinArgs::default()
        };
        let pin = |n: u8| std::fs::read_to_string(dir.path().join(n.to_string())).unwrap();
        let (steer, laser) = open(&p).unwrap();
        // Taken low: laser off, nothing asserted.
        assert_eq!([pin(17), pin(5), pin(6), pin(13)], ["0", "0", "0", "0"]);
        let mut o = Outputs::new(steer, laser);
        o.laser.set_laser(true).unwrap();
        o.apply(Decision::Left).unwrap();
        assert_eq!(
            [pin(17), pin(5), pin(6), pin(13), pin(19)],
            ["1", "0", "1", "0", "0"]
        );
        o.safe().unwrap();
        assert_eq!(
            [pin(17), pin(5), pin(6), pin(13), pin(19)],
            ["0", "0", "0", "0", "1"]
        );
        // PWM pair: duty in per mille.
        let q = PinArgs {
            laser_pin: None,
            pwm_left: Some(12),
            pwm_right: Some(18),
            pwm_frequency: 1000.0,
            cruise: 60,
            turn: 20,
            gpio_mock: Some(dir.path().to_path_buf()),
            ..PinArgs::default()
        };
        let (steer, laser) = open(&q).unwrap();
        let mut o = Outputs::new(steer, laser);
        o.apply(Decision::Forward).unwrap();
        assert_eq!([pin(12), pin(18)], ["600", "600"]);
        o.safe().unwrap();
        assert_eq!([pin(12), pin(18)], ["0", "0"]);
        let bad = PinArgs {
            gpio_mock: Some(dir.path().join("nope")),
            ..p
        };
        assert!(open(&bad).err().unwrap().to_string().contains("nope"));
    }

    #[test]
    fn without_a_pi_opening_pins_is_a_clear_error() {
        if std::path::Path::new("/dev/gpiomem").exists() {
            return; // on a Pi this would really open the pins
        }
        let p = PinArgs {
            laser_pin: Some(17),
            pwm_frequency: 1000.0,
            ..PinArgs::default()
        };
        let e = open(&p).err().expect("no GPIO here").to_string();
        assert!(
            e.contains("GPIO") && e.contains("leave out the pin options"),
            "{e}"
        );
        // No pins: nothing is opened, no error.
        assert!(open(&PinArgs {
            pwm_frequency: 1000.0,
            ..PinArgs::default()
        })
        .is_ok());
    }
}

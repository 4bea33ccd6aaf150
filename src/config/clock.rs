//! Clock: time in integer physics ticks, with the controller and camera rates as exact divisors.

/// Rates that divide the physics rate evenly; time is `tick · timestep`, never an accumulated float.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Clock {
    /// Physics steps per second.
    pub physics_hz: u64,
    /// Physics steps per control tick.
    pub control_every: u64,
    /// Physics steps per camera frame.
    pub camera_every: u64,
    /// Physics steps per logged row.
    pub log_every: u64,
}

/// A rate that does not fit the physics rate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ClockError {
    /// Not a positive finite number.
    #[error("{what} rate {value} Hz must be a positive number")]
    NotPositive {
        /// Which rate.
        what: &'static str,
        /// Its value.
        value: f64,
    },
    /// The physics rate is not a multiple of this rate.
    #[error("{what} rate {value} Hz does not divide the {base} rate {base_hz} Hz into a whole number of steps")]
    DoesNotDivide {
        /// Which rate.
        what: &'static str,
        /// Its value.
        value: f64,
        /// The rate it must divide.
        base: &'static str,
        /// That rate's value.
        base_hz: f64,
    },
    /// The timestep is not 1/N s for a whole N.
    #[error("physics timestep {0} s is not 1/N s for a whole N")]
    Timestep(f64),
}

fn divisor(
    what: &'static str,
    rate: f64,
    base: &'static str,
    base_hz: f64,
) -> Result<u64, ClockError> {
    if !(rate.is_finite() && rate > 0.0) {
        return Err(ClockError::NotPositive { what, value: rate });
    }
    let n = base_hz / rate;
    let k = n.round();
    if k < 1.0 || (n - k).abs() > 1e-9 * n.max(1.0) {
        return Err(ClockError::DoesNotDivide {
            what,
            value: rate,
            base,
            base_hz,
        });
    }
    Ok(k as u64)
}

impl Clock {
    /// From the physics timestep [s] and the control, camera and log rates [Hz]; the camera and
    /// log rates must also be whole multiples of control ticks.
    pub fn new(
        timestep: f64,
        control_hz: f64,
        camera_hz: f64,
        log_hz: f64,
    ) -> Result<Self, ClockError> {
        if !(timestep.is_finite() && timestep > 0.0) {
            return Err(ClockError::Timestep(timestep));
        }
        let hz = (1.0 / timestep).round();
        if (hz * timestep - 1.0).abs() > 1e-9 {
            return Err(ClockError::Timestep(timestep));
        }
        let physics_hz = hz as u64;
        let control_every = divisor("control", control_hz, "physics", hz)?;
        // Exact: control_every divides the physics rate (checked just above).
        let control_rate = hz / control_every as f64;
        let camera_every = divisor("camera", camera_hz, "control", control_rate)? * control_every;
        let log_every = divisor("log", log_hz, "control", control_rate)? * control_every;
        Ok(Clock {
            physics_hz,
            control_every,
            camera_every,
            log_every,
        })
    }

    /// Time of a tick [s].
    pub fn time(&self, tick: u64) -> f64 {
        tick as f64 / self.physics_hz as f64
    }

    /// Control period [s].
    pub fn control_dt(&self) -> f64 {
        self.control_every as f64 / self.physics_hz as f64
    }

    /// The number of physics ticks in `duration` [s] (rounded to whole control ticks).
    pub fn ticks(&self, duration: f64) -> u64 {
        ((duration * self.physics_hz as f64 / self.control_every as f64).round() as u64)
            * self.control_every
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_rates_divide_a_one_millisecond_step() {
        let c = Clock::new(0.001, 1000.0, 10.0, 10.0).unwrap();
        assert_eq!(
            (c.physics_hz, c.control_every, c.camera_every, c.log_every),
            (1000, 1, 100, 100)
        );
        assert_eq!(c.ticks(60.0), 60_000);
        assert_eq!(c.time(12_345), 12.345);
    }

    #[test]
    fn rejects_rates_that_do_not_divide_or_are_not_positive() {
        assert_eq!(
            Clock::new(0.001, 300.0, 10.0, 10.0).unwrap_err().to_string(),
            "control rate 300 Hz does not divide the physics rate 1000 Hz into a whole number of steps"
        );
        assert_eq!(
            Clock::new(0.001, 1000.0, 0.0, 10.0)
                .unwrap_err()
                .to_string(),
            "camera rate 0 Hz must be a positive number"
        );
        assert!(Clock::new(0.001, 1000.0, f64::NAN, 10.0).is_err());
        assert!(Clock::new(0.001, 1000.0, 10.0, 3000.0).is_err());
        assert!(Clock::new(0.0003, 1000.0, 10.0, 10.0).is_err());
    }
}

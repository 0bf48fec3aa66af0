//! A simulated receiver: once the object is within reach they react, grasp it and pull
//! with a force that rises smoothly; variants never pull, grab early during the approach,
//! or bump the object first.

use nalgebra::Vector3;

use super::{
    object::ObjectState,
    population::{Member, Preference},
};

/// How the simulated person behaves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Behaviour {
    /// Waits until the object is presented (brought to them and nearly still within reach),
    /// grasps and pulls.
    Takes,
    /// Never grasps.
    NeverPulls,
    /// Grasps as soon as the object is offered (on its way) within a longer reach, even
    /// while it moves.
    GrabsEarly,
    /// Bumps the object once when it comes within reach (a short impulse, no grasp), then
    /// takes it like `Takes`.
    Bumps,
}

impl std::str::FromStr for Behaviour {
    type Err = String;
    fn from_str(s: &str) -> Result<Behaviour, String> {
        match s {
            "takes" => Ok(Behaviour::Takes),
            "never_pulls" => Ok(Behaviour::NeverPulls),
            "grabs_early" => Ok(Behaviour::GrabsEarly),
            "bumps" => Ok(Behaviour::Bumps),
            other => Err(format!(
                "receiver behaviour must be takes, never_pulls, grabs_early or bumps, got {other:?}"
            )),
        }
    }
}

/// The person's timing and forces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReceiverSettings {
    pub behaviour: Behaviour,
    /// The object is within reach this close (horizontally) to the person (m); `GrabsEarly`
    /// leans out to `early_reach`.
    pub reach: f64,
    pub early_reach: f64,
    /// The object counts as offered once it has moved this far since they first saw it (m):
    /// they wait for the robot to bring it.
    pub offer_margin: f64,
    /// The object counts as presented below this hand speed (m/s).
    pub still_speed: f64,
    /// From within reach (and presented) to the grasp (s).
    pub reaction_time: f64,
    /// The pull's final force (N), its rise time (raised cosine, s), how much it lifts
    /// (vertical over horizontal component) and how far it turns sideways from straight
    /// toward the person (rad).
    pub pull_force: f64,
    pub pull_rise: f64,
    pub pull_lift: f64,
    pub pull_sideways: f64,
    /// The bump of `Bumps`: peak force (N), duration (half sine, s) and direction (rad about
    /// the vertical, from the push toward the robot: π = a knock toward the person).
    pub bump_force: f64,
    pub bump_duration: f64,
    pub bump_angle: f64,
    /// A grasp not answered by the gripper opening is given up after this (s).
    pub patience: f64,
    /// Where they like to take the object ([`population`](super::population)): their reach
    /// time grows with the distance from it, and far from it they do not take the object.
    /// `None`: whatever is presented within reach, after `reaction_time`.
    pub preference: Option<Preference>,
}

impl Default for ReceiverSettings {
    fn default() -> Self {
        ReceiverSettings {
            behaviour: Behaviour::Takes,
            reach: 0.65,
            early_reach: 0.8,
            offer_margin: 0.05,
            still_speed: 0.03,
            reaction_time: 0.4,
            pull_force: 5.0,
            pull_rise: 0.1,
            pull_lift: 0.5,
            pull_sideways: 0.0,
            bump_force: 8.0,
            bump_duration: 0.05,
            bump_angle: 0.0,
            patience: 5.0,
            preference: None,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum State {
    Waiting,
    Reacting { since: f64 },
    Holding { since: f64 },
    GaveUp,
}

/// What the person does to the object now.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Touch {
    /// Force on the object (world frame, N).
    pub force: Vector3<f64>,
    /// They hold the object.
    pub holds: bool,
}

/// The simulated receiver.
#[derive(Debug, Clone, PartialEq)]
pub struct SimReceiver {
    pub settings: ReceiverSettings,
    /// Where they are (world frame, m).
    position: Option<Vector3<f64>>,
    state: State,
    bump_at: Option<f64>,
    /// When the pull began.
    pull_onset: Option<f64>,
    /// Where the object was when they first saw it.
    first_seen: Option<Vector3<f64>>,
    /// Who they are, if a population file says: their preference follows them wherever
    /// they are placed (the robot's start, the odom origin, is "toward the robot").
    person: Option<Member>,
}

impl SimReceiver {
    pub fn new(settings: ReceiverSettings) -> SimReceiver {
        SimReceiver {
            settings,
            position: None,
            state: State::Waiting,
            bump_at: None,
            pull_onset: None,
            first_seen: None,
            person: None,
        }
    }

    pub fn set_position(&mut self, p: Option<Vector3<f64>>) {
        self.position = p.filter(|p| p.iter().all(|v| v.is_finite()));
        self.place_preference();
    }

    /// Makes them `person` of a population (their preferred point, reach time and the
    /// distance beyond which they do not take it), or nobody in particular.
    pub fn set_person(&mut self, person: Option<Member>) {
        self.person = person;
        self.place_preference();
    }

    fn place_preference(&mut self) {
        if let Some(m) = &self.person {
            self.settings.preference = self
                .position
                .map(|p| m.preference_at(p.xy(), nalgebra::Vector2::zeros()));
        }
    }

    pub fn position(&self) -> Option<Vector3<f64>> {
        self.position
    }

    /// When the (latest) pull began (s), if it did.
    pub fn pull_onset(&self) -> Option<f64> {
        self.pull_onset
    }

    /// When the bump began (s), if it did.
    pub fn bump_at(&self) -> Option<f64> {
        self.bump_at
    }

    /// Ready for the next object (after a hand-over).
    pub fn reset(&mut self) {
        self.state = State::Waiting;
        self.bump_at = None;
        self.pull_onset = None;
        self.first_seen = None;
    }

    /// Advances to `now` with the object at `object` moving at `speed`.
    pub fn step(
        &mut self,
        now: f64,
        object: Vector3<f64>,
        speed: f64,
        state: ObjectState,
    ) -> Touch {
        let s = self.settings;
        let Some(me) = self.position else {
            return Touch::default();
        };
        if !state.in_gripper() {
            // taken, fell or nothing there: nothing to pull at
            if matches!(self.state, State::Holding { .. }) {
                self.state = State::Waiting;
            }
            return Touch {
                holds: false,
                ..Touch::default()
            };
        }
        let distance = (object.xy() - me.xy()).norm();
        let first = *self.first_seen.get_or_insert(object);
        let offered = (object - first).norm() >= s.offer_margin;
        let in_reach = offered && distance <= s.reach;
        let in_early_reach = offered && distance <= s.early_reach;
        let toward_me = {
            let d = me.xy() - object.xy();
            let h = if d.norm() > 1e-9 {
                d.normalize()
            } else {
                nalgebra::Vector2::x()
            };
            Vector3::new(h.x, h.y, s.pull_lift).normalize()
        };
        let mut force = Vector3::zeros();
        // the bump: once, when the object first comes within reach
        if s.behaviour == Behaviour::Bumps && in_early_reach && self.bump_at.is_none() {
            self.bump_at = Some(now);
        }
        if let Some(b) = self.bump_at {
            let x = (now - b) / s.bump_duration;
            if (0.0..1.0).contains(&x) {
                let d = object.xy() - me.xy();
                let d = d.try_normalize(1e-9).unwrap_or(nalgebra::Vector2::x());
                let (sn, cs) = s.bump_angle.sin_cos();
                let push = Vector3::new(cs * d.x - sn * d.y, sn * d.x + cs * d.y, 0.0);
                force += push * s.bump_force * (std::f64::consts::PI * x).sin();
            }
        }
        let bump_over = self
            .bump_at
            .is_none_or(|b| now - b >= s.bump_duration * 3.0);
        self.state = match self.state {
            State::Waiting => {
                let ready = match s.behaviour {
                    Behaviour::NeverPulls => false,
                    Behaviour::GrabsEarly => in_early_reach,
                    Behaviour::Takes => in_reach && speed < s.still_speed,
                    Behaviour::Bumps => in_reach && speed < s.still_speed && bump_over,
                };
                // with a preference: not where they would not take it
                let takes_here = s.preference.is_none_or(|p| p.reach_time(&object).is_some());
                if ready && takes_here {
                    State::Reacting { since: now }
                } else {
                    State::Waiting
                }
            }
            State::Reacting { since } if now - since >= reaction(&s, &object) => {
                self.pull_onset = Some(now);
                State::Holding { since: now }
            }
            State::Holding { since } if now - since > s.patience => State::GaveUp,
            other => other,
        };
        let holds = matches!(self.state, State::Holding { .. });
        if let State::Holding { since } = self.state {
            let x = ((now - since) / s.pull_rise).clamp(0.0, 1.0);
            force += toward_me * s.pull_force * 0.5 * (1.0 - (std::f64::consts::PI * x).cos());
        }
        Touch { force, holds }
    }
}

/// How long after the object is ready for them they grasp it (s).
fn reaction(s: &ReceiverSettings, object: &Vector3<f64>) -> f64 {
    s.preference
        .and_then(|p| p.reach_time(object))
        .unwrap_or(s.reaction_time)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The object comes from 0.7 m to 0.4 m of the receiver in the first 0.3 s, then stays.
    fn run(b: Behaviour, speed: f64) -> (Option<f64>, f64) {
        let mut r = SimReceiver::new(ReceiverSettings {
            behaviour: b,
            ..Default::default()
        });
        r.set_position(Some(Vector3::new(1.0, 0.0, 0.9)));
        let mut peak: f64 = 0.0;
        for k in 0..300 {
            let t = k as f64 * 0.01;
            let x = 0.3 + t.min(0.3);
            let touch = r.step(t, Vector3::new(x, 0.0, 1.0), speed, ObjectState::InGripper);
            peak = peak.max(touch.force.norm());
        }
        (r.pull_onset(), peak)
    }

    #[test]
    fn behaviours() {
        let (onset, peak) = run(Behaviour::Takes, 0.0);
        // within reach at 0.05 s (0.65 m), grasped a reaction time later
        assert!((onset.unwrap() - 0.45).abs() < 0.011, "{onset:?}");
        assert!((peak - 5.0).abs() < 1e-9);
        assert_eq!(run(Behaviour::Takes, 0.2).0, None, "not while it moves");
        assert!(run(Behaviour::GrabsEarly, 0.2).0.is_some());
        assert_eq!(run(Behaviour::NeverPulls, 0.0), (None, 0.0));
        let (onset, peak) = run(Behaviour::Bumps, 0.0);
        assert!(onset.unwrap() > 0.5 && peak > 7.5, "{onset:?} {peak}");
        assert!("sometimes".parse::<Behaviour>().is_err());
    }
}

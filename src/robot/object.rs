//! The object the fake robot holds: it stays in the gripper until the gripper opens, then
//! it is the receiver's if they hold it and falls if nobody does (an event tests can see).

/// Where the object is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObjectState {
    /// In the gripper only.
    InGripper,
    /// In the gripper and in the receiver's hand.
    HeldByBoth,
    /// The receiver has it.
    Taken,
    /// The gripper opened while nobody held it.
    Fell,
    /// Nothing in the gripper.
    Empty,
}

impl ObjectState {
    pub fn name(self) -> &'static str {
        match self {
            ObjectState::InGripper => "in_gripper",
            ObjectState::HeldByBoth => "held_by_both",
            ObjectState::Taken => "taken",
            ObjectState::Fell => "fell",
            ObjectState::Empty => "empty",
        }
    }

    /// The gripper carries its weight.
    pub fn in_gripper(self) -> bool {
        matches!(self, ObjectState::InGripper | ObjectState::HeldByBoth)
    }
}

/// The object's properties.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjectSettings {
    /// Mass (kg).
    pub mass: f64,
    /// The object leaves the gripper above this aperture of `hand_motor_joint` (rad).
    pub release_aperture: f64,
    /// Closing the empty gripper below this aperture puts the next object into it (rad):
    /// an operator loading the robot between hand-overs. Negative = never.
    pub reload_below: f64,
}

impl Default for ObjectSettings {
    fn default() -> Self {
        ObjectSettings {
            mass: 0.3,
            release_aperture: 0.4,
            reload_below: 0.1,
        }
    }
}

/// The held object.
#[derive(Debug, Clone, PartialEq)]
pub struct HeldObject {
    pub settings: ObjectSettings,
    state: ObjectState,
    /// The gripper was open since the object left (a close then loads the next one).
    opened: bool,
}

impl HeldObject {
    pub fn new(settings: ObjectSettings, in_gripper: bool) -> HeldObject {
        HeldObject {
            settings,
            state: if in_gripper {
                ObjectState::InGripper
            } else {
                ObjectState::Empty
            },
            opened: false,
        }
    }

    pub fn state(&self) -> ObjectState {
        self.state
    }

    /// The mass the gripper carries (kg).
    pub fn carried_mass(&self) -> f64 {
        if self.state.in_gripper() {
            self.settings.mass
        } else {
            0.0
        }
    }

    /// Advances with the gripper's aperture and whether the receiver holds the object;
    /// returns the new state if it changed.
    pub fn step(&mut self, aperture: f64, receiver_holds: bool) -> Option<ObjectState> {
        let before = self.state;
        let open = aperture > self.settings.release_aperture;
        if open {
            self.opened = true;
        }
        self.state = match self.state {
            ObjectState::InGripper if open => ObjectState::Fell,
            ObjectState::InGripper if receiver_holds => ObjectState::HeldByBoth,
            ObjectState::HeldByBoth if open => ObjectState::Taken,
            ObjectState::HeldByBoth if !receiver_holds => ObjectState::InGripper,
            s @ (ObjectState::Taken | ObjectState::Fell | ObjectState::Empty) => {
                if self.opened && aperture < self.settings.reload_below {
                    self.opened = false;
                    ObjectState::InGripper
                } else {
                    s
                }
            }
            s => s,
        };
        (self.state != before).then_some(self.state)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn taken_when_held_and_opened_falls_when_not_and_reloads_on_close() {
        let mut o = HeldObject::new(ObjectSettings::default(), true);
        assert_eq!(o.step(0.0, true), Some(ObjectState::HeldByBoth));
        assert_eq!(o.step(0.5, true), Some(ObjectState::Taken));
        assert_eq!(o.carried_mass(), 0.0);
        assert_eq!(o.step(0.05, false), Some(ObjectState::InGripper));
        assert_eq!(o.step(1.0, false), Some(ObjectState::Fell));
        // the gripper was open when it fell: closing it loads the next object
        assert_eq!(o.step(0.05, false), Some(ObjectState::InGripper));
        let mut empty = HeldObject::new(ObjectSettings::default(), false);
        assert_eq!(empty.step(0.0, false), None);
    }
}

//! The key-expression table, defined once: a format and a parse helper per key.
//!
//! Every key lives under `clearway/{robot}/`. `{robot}` is the robot's name from the config
//! (default `justin`); it may not contain `/`, `*`, `$`, `?`, `#` or white space, nor start
//! with `@` (Zenoh's verbatim chunks, which wildcards do not match).

use thiserror::Error;

/// The prefix of every clearway key.
pub const ROOT: &str = "clearway";

/// Why a key or a robot name was refused.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum KeyError {
    /// The robot name is empty or has a character Zenoh reserves.
    #[error("robot name {name:?} is not usable in a key expression (it must be non-empty, free of '/', '*', '$', '?', '#' and white space, and not start with '@')")]
    BadRobotName {
        /// The name given.
        name: String,
    },
    /// An object or plan id is empty or has a reserved character.
    #[error("id {id:?} is not usable in a key expression (it must be non-empty, free of '/', '*', '$', '?', '#', and not start with '@')")]
    BadId {
        /// The id given.
        id: String,
    },
    /// The key is not one of the table's.
    #[error("key {key:?} is not a clearway key of robot {robot:?}")]
    NotOurs {
        /// The key received.
        key: String,
        /// The robot it was matched against.
        robot: String,
    },
}

/// A chunk usable in our keys: no separator or wildcard, and not a verbatim chunk (`@...`),
/// which `*` does not match, so the daemon's wildcard subscriptions would never see it.
fn check_chunk(s: &str) -> bool {
    !s.is_empty() && !s.contains(['/', '*', '$', '?', '#']) && !s.starts_with('@')
}

/// The keys of one robot, built from its validated name.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Keys {
    robot: String,
}

/// What a received key names.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ParsedKey {
    /// `perception/scene`.
    Scene,
    /// `perception/objects/{id}`.
    Object(String),
    /// `command`.
    Command,
    /// `plans/{plan_id}`.
    Plan(String),
    /// `plans/{plan_id}/status`.
    PlanStatus(String),
    /// `plans/{plan_id}/cancel`.
    PlanCancel(String),
    /// `executor/feedback`.
    Feedback,
    /// `world`.
    World,
    /// `explain`.
    Explain,
    /// `alive`.
    Alive,
    /// `rejected`.
    Rejected,
}

impl Keys {
    /// The keys of robot `robot`; refuses names Zenoh would misread.
    pub fn new(robot: &str) -> Result<Self, KeyError> {
        if !check_chunk(robot) || robot.chars().any(|c| c.is_whitespace() || c.is_control()) {
            return Err(KeyError::BadRobotName { name: robot.to_owned() });
        }
        Ok(Self { robot: robot.to_owned() })
    }

    /// The robot's name.
    pub fn robot(&self) -> &str {
        &self.robot
    }

    fn key(&self, rest: &str) -> String {
        format!("{ROOT}/{}/{rest}", self.robot)
    }

    /// `clearway/{robot}/perception/scene`: full scenes.
    pub fn scene(&self) -> String {
        self.key("perception/scene")
    }
    /// `clearway/{robot}/perception/objects/{id}`: one object's upsert or delete.
    pub fn object(&self, id: &str) -> Result<String, KeyError> {
        if !check_chunk(id) {
            return Err(KeyError::BadId { id: id.to_owned() });
        }
        Ok(self.key(&format!("perception/objects/{id}")))
    }
    /// `clearway/{robot}/perception/objects/**`: subscription to all object updates, and to
    /// keys below them (`objects/a/b`), which are no object's key: they are received to be
    /// refused, not silently missed.
    pub fn objects_wildcard(&self) -> String {
        self.key("perception/objects/**")
    }
    /// `clearway/{robot}/command`.
    pub fn command(&self) -> String {
        self.key("command")
    }
    /// `clearway/{robot}/plans/{plan_id}`.
    pub fn plan(&self, plan_id: &str) -> Result<String, KeyError> {
        if !check_chunk(plan_id) {
            return Err(KeyError::BadId { id: plan_id.to_owned() });
        }
        Ok(self.key(&format!("plans/{plan_id}")))
    }
    /// `clearway/{robot}/plans/*`: subscription to every plan.
    pub fn plans_wildcard(&self) -> String {
        self.key("plans/*")
    }
    /// `clearway/{robot}/plans/{plan_id}/status`.
    pub fn plan_status(&self, plan_id: &str) -> Result<String, KeyError> {
        Ok(format!("{}/status", self.plan(plan_id)?))
    }
    /// `clearway/{robot}/plans/*/status`: subscription to every plan's status.
    pub fn plan_status_wildcard(&self) -> String {
        self.key("plans/*/status")
    }
    /// `clearway/{robot}/plans/{plan_id}/cancel`: a get (answered with the plan's new status
    /// or an error) or a put (refusals on `rejected`) withdraws a waiting plan or stops an
    /// executing one.
    pub fn plan_cancel(&self, plan_id: &str) -> Result<String, KeyError> {
        Ok(format!("{}/cancel", self.plan(plan_id)?))
    }
    /// `clearway/{robot}/plans/*/cancel`: the daemon's queryable and subscriber for cancels.
    pub fn plan_cancel_wildcard(&self) -> String {
        self.key("plans/*/cancel")
    }
    /// `clearway/{robot}/executor/feedback`.
    pub fn feedback(&self) -> String {
        self.key("executor/feedback")
    }
    /// `clearway/{robot}/world`.
    pub fn world(&self) -> String {
        self.key("world")
    }
    /// `clearway/{robot}/explain`.
    pub fn explain(&self) -> String {
        self.key("explain")
    }
    /// `clearway/{robot}/alive`: the daemon's liveliness token.
    pub fn alive(&self) -> String {
        self.key("alive")
    }

    /// `clearway/{robot}/rejected`: the daemon puts a `RejectionMsg` here for every put it
    /// refused (a malformed scene, a put command naming no object, bad feedback), since a put
    /// has no reply to carry the error.
    pub fn rejected(&self) -> String {
        self.key("rejected")
    }

    /// Says which of this robot's keys `key` is.
    pub fn parse(&self, key: &str) -> Result<ParsedKey, KeyError> {
        let not_ours = || KeyError::NotOurs { key: key.to_owned(), robot: self.robot.clone() };
        let prefix = format!("{ROOT}/{}/", self.robot);
        let rest = key.strip_prefix(&prefix).ok_or_else(not_ours)?;
        let parts: Vec<&str> = rest.split('/').collect();
        let parsed = match parts.as_slice() {
            ["perception", "scene"] => ParsedKey::Scene,
            ["perception", "objects", id] if check_chunk(id) => ParsedKey::Object((*id).to_owned()),
            ["command"] => ParsedKey::Command,
            ["plans", id] if check_chunk(id) => ParsedKey::Plan((*id).to_owned()),
            ["plans", id, "status"] if check_chunk(id) => ParsedKey::PlanStatus((*id).to_owned()),
            ["plans", id, "cancel"] if check_chunk(id) => ParsedKey::PlanCancel((*id).to_owned()),
            ["executor", "feedback"] => ParsedKey::Feedback,
            ["world"] => ParsedKey::World,
            ["explain"] => ParsedKey::Explain,
            ["alive"] => ParsedKey::Alive,
            ["rejected"] => ParsedKey::Rejected,
            _ => return Err(not_ours()),
        };
        Ok(parsed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_key_parses_back() {
        let k = Keys::new("justin").unwrap();
        assert_eq!(k.parse(&k.scene()), Ok(ParsedKey::Scene));
        assert_eq!(k.parse(&k.object("cup_3").unwrap()), Ok(ParsedKey::Object("cup_3".into())));
        assert_eq!(k.parse(&k.command()), Ok(ParsedKey::Command));
        assert_eq!(k.parse(&k.plan("p1").unwrap()), Ok(ParsedKey::Plan("p1".into())));
        assert_eq!(k.parse(&k.plan_status("p1").unwrap()), Ok(ParsedKey::PlanStatus("p1".into())));
        assert_eq!(k.parse(&k.plan_cancel("p1").unwrap()), Ok(ParsedKey::PlanCancel("p1".into())));
        assert_eq!(k.plan_cancel("p1").unwrap(), "clearway/justin/plans/p1/cancel");
        assert_eq!(k.plan_cancel_wildcard(), "clearway/justin/plans/*/cancel");
        assert!(k.plan_cancel("a/b").is_err());
        assert_eq!(k.parse(&k.feedback()), Ok(ParsedKey::Feedback));
        assert_eq!(k.parse(&k.world()), Ok(ParsedKey::World));
        assert_eq!(k.parse(&k.explain()), Ok(ParsedKey::Explain));
        assert_eq!(k.parse(&k.alive()), Ok(ParsedKey::Alive));
        assert_eq!(k.parse(&k.rejected()), Ok(ParsedKey::Rejected));
        assert_eq!(k.command(), "clearway/justin/command");
    }

    #[test]
    fn other_robots_and_bad_names_are_refused() {
        let k = Keys::new("justin").unwrap();
        assert!(k.parse("clearway/justin_b/command").is_err());
        assert!(k.parse("clearway/justin/nonsense").is_err());
        assert!(Keys::new("a/b").is_err());
        assert!(Keys::new("").is_err());
        assert!(Keys::new(" ").is_err());
        assert!(Keys::new("a b").is_err());
        assert!(Keys::new("@x").is_err());
        assert!(k.object("x*").is_err());
        assert!(k.object("@x").is_err());
    }

    #[test]
    fn keys_follow_the_robot_name() {
        let k = Keys::new("rollin").unwrap();
        assert_eq!(k.scene(), "clearway/rollin/perception/scene");
        assert_eq!(k.object("cup_3").unwrap(), "clearway/rollin/perception/objects/cup_3");
        assert_eq!(k.plan_status("p-1").unwrap(), "clearway/rollin/plans/p-1/status");
        assert_eq!(k.feedback(), "clearway/rollin/executor/feedback");
        assert_eq!(k.objects_wildcard(), "clearway/rollin/perception/objects/**");
        assert_eq!(k.parse("clearway/rollin/plans/p-1/status"), Ok(ParsedKey::PlanStatus("p-1".into())));
        assert!(Keys::new("justin").unwrap().parse("clearway/rollin/command").is_err());
        assert!(k.parse("clearway/rollin/plans/p-1/status/extra").is_err());
    }
}

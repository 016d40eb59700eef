//! Contacts allowed for one query only: the hand touching the grasp target, an object carried
//! in the hand. Ids, not names, so the hot path compares integers.

use super::environment::EnvBodyId;
use crate::planner::robot_model::LinkId;

/// Pairs that one query does not check (besides the model's allowed matrix).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct AllowedContacts {
    link_env: Vec<(LinkId, EnvBodyId)>,
    link_link: Vec<(LinkId, LinkId)>,
    /// Bodies every link may touch.
    bodies: Vec<EnvBodyId>,
}

impl AllowedContacts {
    /// No extra contacts allowed.
    pub fn none() -> Self {
        Self::default()
    }

    /// Allows link `link` to touch environment body `body`.
    pub fn allow_env(&mut self, link: LinkId, body: EnvBodyId) -> &mut Self {
        if !self.link_env.contains(&(link, body)) {
            self.link_env.push((link, body));
        }
        self
    }

    /// Allows every link of `links` to touch environment body `body` (the hand's links and
    /// the grasp target).
    pub fn allow_links_env(&mut self, links: &[LinkId], body: EnvBodyId) -> &mut Self {
        for &l in links {
            self.allow_env(l, body);
        }
        self
    }

    /// Allows every link to touch environment body `body` (a body whose contacts the caller
    /// already knows).
    pub fn allow_body(&mut self, body: EnvBodyId) -> &mut Self {
        if !self.bodies.contains(&body) {
            self.bodies.push(body);
        }
        self
    }

    /// Allows links `a` and `b` to touch each other.
    pub fn allow_links(&mut self, a: LinkId, b: LinkId) -> &mut Self {
        let pair = (a.min(b), a.max(b));
        if !self.link_link.contains(&pair) {
            self.link_link.push(pair);
        }
        self
    }

    /// Whether link `link` may touch environment body `body` in this query.
    #[inline]
    pub fn allows_env(&self, link: LinkId, body: EnvBodyId) -> bool {
        self.bodies.contains(&body) || self.link_env.contains(&(link, body))
    }

    /// Whether links `a` and `b` may touch in this query.
    #[inline]
    pub fn allows_links(&self, a: LinkId, b: LinkId) -> bool {
        let pair = (a.min(b), a.max(b));
        self.link_link.contains(&pair)
    }

    /// Whether nothing extra is allowed.
    pub fn is_empty(&self) -> bool {
        self.link_env.is_empty() && self.link_link.is_empty() && self.bodies.is_empty()
    }
}

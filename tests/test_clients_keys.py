"""The client's key table against architecture.md's."""

import pytest

from clearway.keys import Keys


def test_every_key_of_the_table() -> None:
    k = Keys("justin")
    assert k.scene == "clearway/justin/perception/scene"
    assert k.object("cup_3") == "clearway/justin/perception/objects/cup_3"
    assert k.command == "clearway/justin/command"
    assert k.plan("p1") == "clearway/justin/plans/p1"
    assert k.plan_status("p1") == "clearway/justin/plans/p1/status"
    assert k.plans_wildcard == "clearway/justin/plans/*"
    assert k.plan_status_wildcard == "clearway/justin/plans/*/status"
    assert k.plan_cancel("p1") == "clearway/justin/plans/p1/cancel"
    assert k.plan_cancel_wildcard == "clearway/justin/plans/*/cancel"
    assert k.feedback == "clearway/justin/executor/feedback"
    assert k.world == "clearway/justin/world"
    assert k.explain == "clearway/justin/explain"
    assert k.alive == "clearway/justin/alive"
    assert k.rejected == "clearway/justin/rejected"
    assert Keys("justin_b").command == "clearway/justin_b/command"


def test_plan_id_parsing() -> None:
    k = Keys("justin")
    assert k.plan_id_of("clearway/justin/plans/abc") == "abc"
    assert k.plan_id_of("clearway/justin/plans/abc/status") is None
    assert k.plan_id_of(k.plan_cancel("abc")) is None
    assert k.plan_id_of(k.plan_cancel_wildcard) is None
    assert k.plan_id_of("clearway/justin/plans/cancel") == "cancel", "a plan may be named `cancel`"
    assert k.plan_id_of("clearway/justin_b/plans/abc") is None


@pytest.mark.parametrize("bad", ["", "a/b", "x*", "q?", "h#", "d$"])
def test_reserved_characters_are_refused(bad: str) -> None:
    with pytest.raises(ValueError):
        Keys(bad)
    with pytest.raises(ValueError):
        Keys("justin").object(bad)
    with pytest.raises(ValueError):
        Keys("justin").plan_cancel(bad)


def test_cancel_keys_match_zenohs_idea_of_the_wildcards() -> None:
    """The cancel key is under `plans/*/cancel` (what the daemon serves), and neither under
    `plans/*` (the plans an executor runs) nor under `plans/*/status`."""
    import zenoh

    k = Keys("justin")
    cancel = zenoh.KeyExpr(k.plan_cancel("p1"))
    assert zenoh.KeyExpr(k.plan_cancel_wildcard).intersects(cancel)
    assert not zenoh.KeyExpr(k.plans_wildcard).intersects(cancel)
    assert not zenoh.KeyExpr(k.plan_status_wildcard).intersects(cancel)
    assert not zenoh.KeyExpr(k.plan_cancel_wildcard).intersects(zenoh.KeyExpr(k.plan_status("p1")))


def test_verbatim_chunks_and_white_space_in_robot_names_are_refused() -> None:
    """`@x` is a Zenoh verbatim chunk (wildcards do not match it), as in `proto/src/keys.rs`."""
    for bad in ["@x", " ", "a b", "tab\there"]:
        with pytest.raises(ValueError):
            Keys(bad)
    with pytest.raises(ValueError):
        Keys("justin").object("@cup")
    with pytest.raises(ValueError):
        Keys("justin").plan_cancel("@p1")
    assert Keys("justin").object("cup@2") == "clearway/justin/perception/objects/cup@2"

"""The keyboard fallback and switching the controlled player, through the input queue."""


from components.rally import PlayerNumber
from components.user import Control, KeyKick, KickChoice, UserStream
from engine.motion.motion_db import side_of
from game.match import Match


def test_a_typed_kick_is_played_at_the_user_s_next_touch():
    match = Match(seed=1)
    db = match.db
    attack = db.class_names.index("attack")
    match.inputs.push(KeyKick, tick=0, foot=0, direction=90.0, kick_class=attack)     # left foot, 90 degrees, attack
    match.step()
    kick = match.user_kicks[-1]
    hit = kick["hit"]
    assert db.hits.kick_class[hit] == attack
    assert side_of(db.joint_names[int(db.hits.bone[hit])], match.spec.mirror_prefixes) == "left"
    assert kick["foot"] == "left" and kick["direction"] == 90.0 and kick["start_tick"] == -1
    mine = [p for p in match.passes if p["passer"] == match.user_player]
    assert mine[0]["hit"] == hit and mine[0]["D_m"] == 0.0          # the user serves with it
    assert match.world.get(match.players[match.user_player], KickChoice.hit) == -1   # used once


def test_switching_the_controlled_player_moves_the_user_s_stream():
    match = Match(seed=1)
    w = match.world
    assert w.has(match.players[match.user_player], UserStream)
    match.inputs.push(Control, tick=0, player=1)
    match.step()
    holders = [e for e in match.players if w.has(e, UserStream)]
    assert holders == [match.players[1]] and w.get(match.players[1], PlayerNumber.number) == 1
    match.inputs.push(Control, tick=1, player=7)                    # no such player: nothing moves
    match.step()
    assert [e for e in match.players if w.has(e, UserStream)] == [match.players[1]]


def test_typed_kicks_replay_bit_for_bit(tmp_path):
    def run(record=None, replay=None):
        m = Match(seed=5)
        if replay:
            m.inputs.load(replay)
        else:
            m.inputs.record_to(record)
            m.inputs.push(KeyKick, tick=10, foot=1, direction=-45.0, kick_class=1)
            m.inputs.push(Control, tick=200, player=1)
            m.inputs.push(KeyKick, tick=201, foot=0, direction=0.0, kick_class=2)
        m.run(600)
        m.inputs.close()
        return m.world.state_hash()

    path = tmp_path / "keys.rec"
    assert run(record=path) == run(replay=path)

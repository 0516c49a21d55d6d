"""The motion database's arrays as the player-motion kernel reads them, prepared once (a
resource, not state): link sections per frame, rest bone lengths, and the motion-matching
searches by D_p that would otherwise run mid-game, done at start-up."""

from __future__ import annotations

import numpy as np

from engine.motion.errors import MotionError
from engine.motion.motion_db import MotionDatabase, Playback, TransitionParams
from engine.motion.quality import bones_of
from engine.motion.transitions import nearest_link_frame


class MotionTables:
    """The database arrays the motion kernel reads, prepared once (a resource, not state)."""

    KERNEL_TABLES = ("positions", "facings", "link_first", "link_last", "link_of_frame", "t_from", "t_to", "t_cost",
                     "feat_pos", "feat_vel", "w_p", "w_v", "fallback_to", "fallback_link", "end_to", "end_link",
                     "parents", "bone_lengths", "root", "ahead", "clip_first", "link_room")

    def __init__(self, db: MotionDatabase, playback: Playback, weights: TransitionParams, max_joints: int):
        if len(db.joint_names) > max_joints:
            raise MotionError(f"the skeleton has {len(db.joint_names)} joints; players hold at most {max_joints}")
        self.db = db
        self.playback = playback
        self.weights = weights  # D_p's, for transitions found at run time
        self.positions = np.ascontiguousarray(db.positions)
        self.facings = np.ascontiguousarray(db.facing)
        self.link_first = db.links.first.astype(np.int64)
        self.link_last = db.links.last.astype(np.int64)
        self.link_of_frame = np.full(db.positions.shape[0], -1, np.int64)
        for k, (a, b) in enumerate(zip(self.link_first, self.link_last)):
            self.link_of_frame[a:b + 1] = k
        self.root = db.root
        self.parents = db.skeleton_parents.astype(np.int64)
        child = np.flatnonzero(self.parents >= 0)
        self.bone_lengths = np.zeros(self.parents.shape[0])  # any frame of the rigid clips gives them
        self.bone_lengths[child] = np.linalg.norm(db.positions[0, child] - db.positions[0, self.parents[child]], axis=1)
        self.body_bones = bones_of(self.parents, db.positions)   # the capsules a planned flight must clear
        self.reach_from_root = chain_reach(self.parents, self.bone_lengths, self.root)
        self.root_height, self.root_across, self.frame_extent = root_offsets(self.positions, self.root)   # (per frame)
        # The motion-matching searches the kernel would otherwise run mid-game (each a scan of
        # every link frame by D_p), done once: from each link section's last frame, and from
        # the last frame of each hit that ends its clip.
        w_p, w_v = weights.position_weight, weights.velocity_weight
        # A frame landed on by such a search leaves a link's least play and one transition window.
        self.link_room = playback.min_link_frames_played + weights.window_frames
        searches = [nearest_link_frame(int(last), k, self.link_room, self.link_first, self.link_last, db.feat_pos,
                                       db.feat_vel, w_p, w_v) for k, last in enumerate(self.link_last)]
        self.fallback_to = np.array([to for to, _ in searches], np.int64)
        self.fallback_link = np.array([j for _, j in searches], np.int64)
        frames = db.positions.shape[0]
        self.end_to = np.full(frames, -1, np.int64)
        self.end_link = np.full(frames, -1, np.int64)
        for last in np.unique(db.hits.last).tolist():
            if last + 1 >= frames or self.link_of_frame[last + 1] < 0:
                self.end_to[last], self.end_link[last] = nearest_link_frame(
                    int(last), -1, self.link_room, self.link_first, self.link_last, db.feat_pos, db.feat_vel, w_p, w_v)
        # Where each frame's clip takes the root (x, z, in the clip) over the next
        # look_ahead_frames, or to its clip's end: the trajectory a transition is chosen by.
        ends = np.append(db.clip_start[1:], frames).astype(np.int64)
        clip_end = np.repeat(ends, np.diff(np.append(db.clip_start, frames)))
        self.clip_first = np.repeat(db.clip_start.astype(np.int64), np.diff(np.append(db.clip_start, frames)))
        later = np.minimum(np.arange(frames) + playback.look_ahead_frames, clip_end - 1)
        self.ahead = np.ascontiguousarray((db.positions[later, self.root] - db.positions[:, self.root])[:, [0, 2]])
        # The constant tables the kernel unpacks, in the order KERNEL_TABLES names them.
        named = dict(vars(self), t_from=db.T_from, t_to=db.T_to, t_cost=db.T_cost, feat_pos=db.feat_pos,
                     feat_vel=db.feat_vel, w_p=w_p, w_v=w_v)
        self.kernel_tables = tuple(named[n] for n in self.KERNEL_TABLES)


def chain_reach(parents: np.ndarray, bone_lengths: np.ndarray, root: int) -> float:
    """The longest chain of bones from the root (m): in any pose with these bone lengths,
    no joint is farther from the root than this."""
    along = np.full(parents.shape[0], -1.0)
    along[root] = 0.0
    while (along < 0.0).any():   # parents first, in whatever order the skeleton lists them
        ready = (along < 0.0) & (along[parents] >= 0.0) & (parents >= 0)
        along[ready] = along[parents[ready]] + bone_lengths[ready]
    return float(along.max())


LOWEST, HIGHEST, WIDEST, FARTHEST = 0, 1, 2, 3   # root_offsets' frame extent columns


def root_offsets(positions: np.ndarray, root: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where each joint is from the root in each database frame: its height above it
    (frames, joints; below: negative) and its distance across from the root's vertical
    (frames, joints); and each frame's extent (frames, 4): its LOWEST and HIGHEST joint's
    height, its WIDEST joint's distance across and its FARTHEST joint's distance. A placed
    pose keeps them (its placement turns about the vertical and shifts), so they bound where
    an unlifted body's bones can be."""
    offset = positions - positions[:, root:root + 1]
    height = np.ascontiguousarray(offset[:, :, 1])
    across = np.ascontiguousarray(np.hypot(offset[:, :, 0], offset[:, :, 2]))
    extent = np.stack([height.min(axis=1), height.max(axis=1), across.max(axis=1),
                       np.linalg.norm(offset, axis=2).max(axis=1)], axis=1)
    return height, across, np.ascontiguousarray(extent)

"""The credits: shown by `footvolley credits` and in the game."""

CREDITS = """footvolley: ball-sport scenes from motion capture and a user's imitated kick.
Method: Choi, Kim, Kim and Kang, "Generating a Ball Sport Scene in a Virtual Environment" (2019).

Motion capture: CMU Graphics Lab Motion Capture Database, subject 10 (trials 10_01-10_06),
BVH conversion by Bruce Hahne (cgspeed).
The data used in this project was obtained from mocap.cs.cmu.edu.
The database was created with funding from NSF EIA-0196217.

Techniques: inertialization and foot locking after Daniel Holden's Motion-Matching;
motion warping (Witkin and Popovic, 1995) and hierarchical displacement mapping (Lee and Shin, 1999).

Libraries: numpy, numba, pyglet, pyserial, hidapi, matplotlib, tqdm, Ray, OpenCV, MediaPipe
(its pose models, Apache-2.0; the lite one from npm's @mediapipe/pose)."""

# What the grader tells students and instructors, in English. Every key here must also be in
# es.yaml with the same {placeholders} (tests/test_grade_messages.py checks it). Texts are
# Python format strings: a literal brace is written {{ or }}.

code:                       # one entry per diagnosis code of lagdyn/grade/codes.py
  gravity_sign:
    title: G has the wrong sign
    advice: "g is the row vector [g_x, g_y, g_z, 0] of the gravity acceleration in the base frame, pointing down (e.g. [0, 0, −9.81, 0] when z0 points up), and G_i = Σ_j −m_j g U_ji ʲr_j carries a minus sign."
  gravity_magnitude:
    title: "|g| is not the robot's"
    advice: "Use the robot's gravity exactly (the robot file's 'gravity'), not a rounded 9.8 or 10."
  missing_gravity:
    title: G is missing
    advice: "τ = M q̈ + C + G needs the gravity vector G(q) of L9."
  coriolis_factor:
    title: The Coriolis cross terms are off by a factor
    advice: "C_i = Σ_k Σ_m h_ikm q̇_k q̇_m runs over every ordered pair (k, m): each cross term k ≠ m appears twice (h_ikm = h_imk). Summing only m ≥ k counts it once."
  missing_coriolis:
    title: The Coriolis terms (k ≠ m) are missing
    advice: "Only the centrifugal terms h_ikk q̇_k² are there: C_i sums h_ikm q̇_k q̇_m over all k and m, not only k = m."
  missing_centrifugal:
    title: The centrifugal terms (k = m) are missing
    advice: "The terms h_ikk q̇_k² belong to C_i = Σ_k Σ_m h_ikm q̇_k q̇_m as well."
  dh_convention:
    title: The DH table is read in the other convention
    advice: "This robot's table is {convention}: build ^(i-1)A_i = {formula}."
  com_frame:
    title: A centre of mass is expressed in the wrong frame
    advice: "ʲr_j (and J_j) must be the centre of mass of link j in its own frame j — the frame at the end of ^(j-1)A_j — not in frame j−1."
  parallel_axis:
    title: The link inertias are taken about the wrong point
    advice: "J_i = ∫ r rᵀ dm is about the origin of frame i: from the inertia about the centre of mass I_c, I_o = I_c + m (|c|² 1 − c cᵀ) (parallel-axis theorem), then Σ = ½ tr(I_o) 1 − I_o. Don't shift twice, don't skip the shift."
  degrees:
    title: Angles are treated as degrees
    advice: "Everything is in radians: convert the table's degrees once (np.radians), and don't convert q, which already is in radians."
  joint_order:
    title: The joints are in a different order
    advice: "q[0] is joint 1, the one nearest the base, and row/column i of M, C, G belongs to joint i+1 — in the order of the robot's table."
  integration_step:
    title: The Euler step is not the course's
    advice: "q̇(t+Δt) = q̇ + q̈ Δt and q(t+Δt) = q + q̇ Δt + ½ q̈ Δt², with q̈ from the dynamic model at (q, q̇, τ) of the start of the step."
  not_symmetric:
    title: M is not symmetric
    advice: "m_ij = Σ_{{k=max(i,j)}}^{{n}} Tr(U_kj J_k U_kiᵀ): the sum starts at max(i, j) and M = Mᵀ."
  mismatch:
    title: The values differ from the reference and from every known mistake
    advice: "Check those entries step by step against the course (L2 A matrices, L3 U_ij, L5 J_i, ...)."
  wrong_shape:
    title: The output has the wrong shape
    advice: "return {expected}."
  wrong_type:
    title: The output is not a set of numbers
    advice: "return a list, a numpy array or a SymPy Matrix of plain numbers."
  nan:
    title: The output contains NaN or infinity
    advice: "look for a division by zero, np.empty without filling, or a singular matrix."
  exception:
    title: The function raised an error
    advice: ""
  timeout:
    title: The code took too long
    advice: ""
  memory:
    title: The code ran out of memory
    advice: ""
  crash:
    title: The process running the code ended
    advice: ""
  protocol:
    title: The code interfered with the grader
    advice: ""
  blocked_import:
    title: The code imports a library this assignment does not allow
    advice: "Implement the model yourself; lagdyn, Pinocchio and MuJoCo are not available to submissions."
  missing_function:
    title: The function is not defined
    advice: ""
  unreadable:
    title: The submission could not be read
    advice: ""

part:                       # the graded parts: display name (unless the assignment names it) and what it computes
  inertia_matrix: {name: inertia_matrix, what: "M(q), the inertia matrix"}
  coriolis: {name: coriolis, what: "C(q, q̇), the Coriolis and centrifugal vector"}
  gravity_vector: {name: gravity_vector, what: "G(q), the gravity vector"}
  inverse_dynamics: {name: inverse_dynamics, what: "τ = M(q) q̈ + C(q, q̇) + G(q)"}
  forward_dynamics: {name: forward_dynamics, what: "q̈ = M⁻¹ (τ − C − G)"}
  euler_step: {name: euler_step, what: "one explicit Euler step (q, q̇) → (q, q̇)(t + Δt)"}

shape:
  matrix: "a {n}×{n} matrix"
  pair: "a pair (q_next, qd_next) of {n} values each"
  vector: "a vector of {n} values"

dh:
  standard: standard DH
  modified: modified DH

variant:                    # the mistaken models of lagdyn/grade/variants.py, as "the model with ..."
  cross_once: "cross terms h_ikm q̇_k q̇_m (k ≠ m) counted once"
  cross_four: cross terms counted four times
  no_cross: only the k = m terms of C
  no_centrifugal: only the k ≠ m terms of C
  no_coriolis: "no C(q, q̇) at all"
  gravity_flipped: g with the wrong sign
  gravity_value: "|g| = {value} m/s² instead of {robot}"
  gravity_flipped_value: "g with the wrong sign and |g| = {value} m/s²"
  no_gravity: no G(q) at all
  both: "{coriolis}; {gravity}"
  other_convention: "the DH table read as {convention}"
  course_q: "modified-DH matrices with the standard-DH U_ij = ⁰A_(j-1) Q_j ^(j-1)A_i"
  table_in_radians: the table's angles (in degrees) used as radians
  com_frame_prev: centres of mass given in frame i-1 used in frame i
  com_frame_next: centres of mass converted to frame i the wrong way
  no_steiner: inertia about the COM used as the inertia about the frame origin
  double_steiner: inertia about the frame origin used as the inertia about the COM
  q_in_degrees: q treated as degrees (np.radians(q) inside)
  order_reversed: joint order reversed
  order_swapped: "joint order joints {a} and {b} swapped"
  input_order_reversed: "joint order reversed when reading q, q̇"
  input_order_swapped: "joint order joints {a} and {b} swapped when reading q, q̇"
  semi_implicit: "q(t+Δt) = q + q̇(t+Δt) Δt (semi-implicit Euler)"
  no_half_step: "q(t+Δt) = q + q̇ Δt without the ½ q̈ Δt² term"

diagnosis:                  # sentences the grader builds around the codes
  left_out: "left out {count} link(s) or special file(s): {names}"
  not_run: "the time limit for the whole submission was reached before this part: it was not run"
  sandbox_note: "sandbox: {error}"
  restarted: "{part}: {message}; the code was started again for the next part"
  matrix_shape: "{function} returned shape {shape}, expected a {n}×{n} matrix"
  wrong_shape: "returned shape {shape}, expected {words} (shape {expected})"
  nan: "{count} of {size} values are NaN or infinite"
  no_function: "No function {names} is defined"
  or: " or "
  stopped_before: "; the code stopped with {type}: {message}{where} before defining it"
  count: " ({count} of {total} samples)"
  structural: "{title}{count}: {message}"
  not_symmetric: "{title} in {count} of {total} samples (max |M − Mᵀ| = {error}). {advice}"
  fix_pieces: " Fix the pieces first: {found}."
  piece: "{part} has {code}"
  match: "{title}: your values match the model with {label} ({agree} of {total} samples). {advice}"
  mismatch: "{title} in {count} of {total} samples{where}. {advice}"
  nearest: " The nearest known mistake is {label} ({codes}), but it does not explain the values fully: maybe two mistakes together."
  entries: " (entries that differ: {names}{more})"
  more: " and {count} more"
  joint: "joint {i}"

sandbox:                    # how the process running the submission ended or misbehaved (sandbox.py, channel.py)
  no_answer: "no answer within {seconds} s {what}: the process was stopped"
  load_too_long: "the top-level code did not finish within the time limit{cell}: the process was stopped"
  running_cell: " (it was running {cell})"
  total_time: "the time limit for the whole submission was reached {what}: the process was stopped"
  out_of_memory: "the process ran out of memory {what} ({how})"
  cpu_time: "the process used up its CPU time {what} ({how})"
  ended: "the process ended {what} ({how})"
  still_running: still running
  killed_by: "killed by signal {signal}"
  exited: "exited with status {status}"
  while_sending: while sending inputs
  while_receiving: while receiving its inputs
  while_loading: "while running the submission's top-level code"
  in_call: "in {function} (sample {sample})"
  wrote_to_channel: "the submission wrote to the grader's channel"
  oversized: "oversized message on the grader's channel"
  unreadable: "unreadable message on the grader's channel"
  unexpected: "unexpected message from the submission's process"
  malformed_frame: "the submission's process sent a malformed '{kind}' message (a field of the wrong type or out of range)"
  out_of_order: "the submission wrote to the grader's channel (malformed or out-of-order answer)"
  inconsistent_shape: answer with an inconsistent shape
  malformed_answer: "the submission wrote to the grader's channel (malformed answer)"

student_robot:              # a robot file the submission brings (student_robot.py), read with limits
  no_robot: no robot was given
  no_file: "the submission has no {file} and no robot was given"
  too_large: "larger than {mb} MB"
  not_built: "cannot be read ({error})"
  too_slow: "took longer than {seconds} s to read (too large or too deeply nested)"
  needs_memory: it needs too much memory
  reader_status: "the reader ended with status {status}"
  limits: "cannot be read within the grader's limits ({how}: e.g. YAML aliases that expand to a huge document)"
  expands: "its contents expand to more than {mb} MB (YAML aliases?)"
  not_utf8: not UTF-8 text
  not_yaml: "not valid YAML ({problem})"
  unreadable_yaml: "not readable YAML ({error}: nested too deeply or a number too long)"
  too_many_joints: "at most {max_dof} joints can be graded, got {count}"
  out_of_range: "cannot be read ({error}: a value out of range or nested too deeply)"

submission:                 # a submission that cannot be read (submission.py)
  cannot_read: "{file}: cannot read ({error})"
  symlink: "{file}: is a symbolic link (submissions must be plain files or folders)"
  not_file: "{file}: not a file or folder"
  not_source: "{file}: expected a .py file or an .ipynb notebook, got '{entry}'"
  too_large: "{file}: larger than {mb} MB"
  too_many_files: "{file}: more than {count} files"
  too_large_total: "{file}: larger than {mb} MB in all"
  no_source: "{file}: no .py file or .ipynb notebook in the folder"
  several: "{file}: several candidate files ({names}); the assignment's 'entry' must name the one to grade"
  not_utf8: "{file}: not UTF-8 text"
  nul_bytes: "{file}: contains NUL bytes (not a Python source file)"
  not_notebook: "{file}: not a readable notebook ({error})"

feedback:                   # results.json, feedback.md and the terminal
  samples_within: "{passed} of {total} samples within tolerance: {score} / {weight} points."
  graded_function: " (graded function: {function})"
  worst_sample: "Worst sample (#{sample}): {inputs}"
  expected: "expected: {value}"
  got: "got:      {value}"
  largest_difference: "largest difference {error} at {at}"
  load_error: "Your code raised {type}: {message}{where} while it was loaded.{more}"
  next_cells_ran: " The next cells still ran."
  notebook: "Notebook: {note}."
  no_isolation: "Note: this grader ran without operating-system isolation."
  default_title: Dynamic model
  overall: "{title}: {score} / {max_score} points (robot {robot}, graded in {seconds} s)."
  printed: "Your code printed (first part):"
  heading: "{title}: feedback"
  score_line: "**Score: {score} / {max_score}**. Robot `{robot}`, file {file}, graded in {seconds} s."
  table_header: "| Part | Score | Samples | Diagnosis |"
  correct: correct
  course_step: " (course step {step})"
  worst_heading: "Worst sample:"
  sample: "sample #{sample}"
  while_running: While running your code
  printed_heading: What your code printed (first part)
  term_title: "{title}: {file} on {robot}"
  term_part: part
  term_score: score
  term_samples: samples
  term_diagnosis: diagnosis
  term_total: "total {score} / {max_score}   ({seconds} s, isolation: {level})"
  batch_done: "{graded} graded, {skipped} already graded, {failed} failed; gradebook: {gradebook} (wall {wall} s, CPU {cpu} s)"
  wrote: "wrote {results} and {feedback}"
  grader_failed: "The grader could not grade this submission ({error}). This is not a mistake in your code: your instructor has been told."

summary:                    # the class summary of grade-batch (summary.md, summary.html)
  title: "{title}: class summary"
  overview: "{count} submissions, robot {robot}. Mean score {mean} / {max_score}, median {median}; {full} with full marks."
  parts_heading: Scores per part
  part_table_header: "| Part | Mean | Median | Full marks | Zero |"
  codes_heading: What the class got wrong
  codes_intro: "How many submissions got each diagnosis (a submission counts once per code)."
  code_table_header: "| Diagnosis | Course step | Submissions | Parts | What it means |"
  no_codes: Every graded part of every submission is correct.
  failed_heading: Submissions that failed to run
  failed_intro: "Their code raised, timed out, ran out of memory, crashed, returned no numbers or could not be read:"
  failed_table_header: "| Submission | Score | Diagnoses | First message |"
  no_failed: Every submission ran.
  grader_errors: "The grader itself failed on {count} submission(s) (see the gradebook's status column)."
  plot_scores: Score distribution per part
  plot_codes: Diagnoses in the class
  axis_points: points
  axis_submissions: submissions

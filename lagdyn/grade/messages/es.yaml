# Lo que el corrector dice a estudiantes y profesores, en español, con los términos del curso.
# Cada clave de en.yaml está aquí con los mismos {campos} (tests/test_grade_messages.py lo
# comprueba). Son cadenas de formato de Python: una llave literal se escribe {{ o }}.

code:
  gravity_sign:
    title: G tiene el signo cambiado
    advice: "g es el vector fila [g_x, g_y, g_z, 0] de la aceleración de la gravedad en la base, hacia abajo (p. ej. [0, 0, −9.81, 0] si z0 apunta hacia arriba), y el vector de gravedad G_i = Σ_j −m_j g U_ji ʲr_j lleva un signo menos."
  gravity_magnitude:
    title: "|g| no es la del robot"
    advice: "Usa exactamente la gravedad del robot (el campo 'gravity' del fichero del robot), no 9.8 ni 10 redondeados."
  missing_gravity:
    title: Falta el vector de gravedad G
    advice: "τ = M q̈ + C + G necesita el vector de gravedad G(q) de L9."
  coriolis_factor:
    title: Los términos cruzados de Coriolis están multiplicados por un factor
    advice: "C_i = Σ_k Σ_m h_ikm q̇_k q̇_m recorre todos los pares ordenados (k, m): cada término cruzado k ≠ m aparece dos veces (h_ikm = h_imk). Sumar solo m ≥ k lo cuenta una vez."
  missing_coriolis:
    title: Faltan los términos de Coriolis (k ≠ m)
    advice: "Solo están los términos centrífugos h_ikk q̇_k²: C_i suma h_ikm q̇_k q̇_m para todos los k y m, no solo k = m."
  missing_centrifugal:
    title: Faltan los términos centrífugos (k = m)
    advice: "Los términos h_ikk q̇_k² también forman parte de C_i = Σ_k Σ_m h_ikm q̇_k q̇_m."
  dh_convention:
    title: La tabla se ha leído con el otro convenio de Denavit–Hartenberg
    advice: "La tabla de este robot sigue el {convention}: construye ^(i-1)A_i = {formula}."
  com_frame:
    title: Un centro de masas está expresado en el sistema equivocado
    advice: "ʲr_j (y J_j) debe ser el centro de masas del eslabón j en su propio sistema j — el del extremo de ^(j-1)A_j —, no en el sistema j−1."
  parallel_axis:
    title: Las inercias de los eslabones están tomadas respecto al punto equivocado
    advice: "J_i = ∫ r rᵀ dm es respecto al origen del sistema i: a partir de la inercia respecto al centro de masas I_c, I_o = I_c + m (|c|² 1 − c cᵀ) (teorema de Steiner), y luego Σ = ½ tr(I_o) 1 − I_o. No desplaces dos veces ni te saltes el desplazamiento."
  degrees:
    title: Los ángulos se tratan como grados
    advice: "Todo va en radianes: convierte una sola vez los grados de la tabla (np.radians) y no conviertas q, que ya está en radianes."
  joint_order:
    title: Las articulaciones están en otro orden
    advice: "q[0] es la articulación 1, la más cercana a la base, y la fila/columna i de M, C, G corresponde a la articulación i+1, en el orden de la tabla del robot."
  integration_step:
    title: El paso de Euler no es el del curso
    advice: "q̇(t+Δt) = q̇ + q̈ Δt y q(t+Δt) = q + q̇ Δt + ½ q̈ Δt², con q̈ del modelo dinámico en el (q, q̇, τ) del principio del paso."
  not_symmetric:
    title: La matriz de inercia M no es simétrica
    advice: "m_ij = Σ_{{k=max(i,j)}}^{{n}} Tr(U_kj J_k U_kiᵀ): la suma empieza en max(i, j) y M = Mᵀ."
  mismatch:
    title: Los valores no coinciden con la referencia ni con ningún error conocido
    advice: "Revisa esas componentes paso a paso con el curso (L2 matrices A, L3 U_ij, L5 J_i, ...)."
  wrong_shape:
    title: El resultado tiene una forma equivocada
    advice: "devuelve {expected}."
  wrong_type:
    title: El resultado no es un conjunto de números
    advice: "devuelve una lista, un array de numpy o una Matrix de SymPy de números."
  nan:
    title: El resultado contiene NaN o infinito
    advice: "busca una división por cero, un np.empty sin rellenar o una matriz singular."
  exception:
    title: La función lanzó un error
    advice: ""
  timeout:
    title: El código tardó demasiado
    advice: ""
  memory:
    title: El código se quedó sin memoria
    advice: ""
  crash:
    title: El proceso que ejecutaba el código terminó
    advice: ""
  protocol:
    title: El código interfirió con el corrector
    advice: ""
  blocked_import:
    title: El código importa una biblioteca que esta práctica no permite
    advice: "Implementa tú el modelo; lagdyn, Pinocchio y MuJoCo no están disponibles para las entregas."
  missing_function:
    title: La función no está definida
    advice: ""
  unreadable:
    title: No se ha podido leer la entrega
    advice: ""

part:
  inertia_matrix: {name: matriz de inercia, what: "M(q), la matriz de inercia"}
  coriolis: {name: Coriolis, what: "C(q, q̇), el vector de términos de Coriolis y centrífugos"}
  gravity_vector: {name: vector de gravedad, what: "G(q), el vector de gravedad"}
  inverse_dynamics: {name: dinámica inversa, what: "el par τ = M(q) q̈ + C(q, q̇) + G(q)"}
  forward_dynamics: {name: dinámica directa, what: "q̈ = M⁻¹ (τ − C − G)"}
  euler_step: {name: paso de Euler, what: "un paso de Euler explícito (q, q̇) → (q, q̇)(t + Δt)"}

shape:
  matrix: "una matriz {n}×{n}"
  pair: "un par (q_next, qd_next) de {n} valores cada uno"
  vector: "un vector de {n} valores"

dh:
  standard: convenio de Denavit–Hartenberg estándar
  modified: convenio de Denavit–Hartenberg modificado

variant:
  cross_once: "los términos cruzados h_ikm q̇_k q̇_m (k ≠ m) contados una vez"
  cross_four: los términos cruzados contados cuatro veces
  no_cross: solo los términos k = m de C
  no_centrifugal: solo los términos k ≠ m de C
  no_coriolis: "sin C(q, q̇)"
  gravity_flipped: g con el signo cambiado
  gravity_value: "|g| = {value} m/s² en lugar de {robot}"
  gravity_flipped_value: "g con el signo cambiado y |g| = {value} m/s²"
  no_gravity: sin G(q)
  both: "{coriolis}; {gravity}"
  other_convention: "la tabla leída con el {convention}"
  course_q: "matrices de Denavit–Hartenberg modificado con la U_ij del estándar, U_ij = ⁰A_(j-1) Q_j ^(j-1)A_i"
  table_in_radians: los ángulos de la tabla (en grados) usados como radianes
  com_frame_prev: los centros de masas dados en el sistema i-1 usados en el sistema i
  com_frame_next: los centros de masas pasados al sistema i al revés
  no_steiner: la inercia respecto al centro de masas usada como inercia respecto al origen del sistema
  double_steiner: la inercia respecto al origen del sistema usada como inercia respecto al centro de masas
  q_in_degrees: q tratado como grados (np.radians(q) dentro)
  order_reversed: las articulaciones en orden inverso
  order_swapped: "las articulaciones {a} y {b} intercambiadas"
  input_order_reversed: "las articulaciones en orden inverso al leer q, q̇"
  input_order_swapped: "las articulaciones {a} y {b} intercambiadas al leer q, q̇"
  semi_implicit: "q(t+Δt) = q + q̇(t+Δt) Δt (Euler semiimplícito)"
  no_half_step: "q(t+Δt) = q + q̇ Δt sin el término ½ q̈ Δt²"

diagnosis:
  left_out: "se han omitido {count} enlace(s) o fichero(s) especiales: {names}"
  not_run: "se alcanzó el tiempo límite de toda la entrega antes de esta parte: no se ha ejecutado"
  sandbox_note: "entorno aislado: {error}"
  restarted: "{part}: {message}; el código se volvió a arrancar para la parte siguiente"
  matrix_shape: "{function} devolvió la forma {shape}; se esperaba una matriz {n}×{n}"
  wrong_shape: "devolvió la forma {shape}; se esperaba {words} (forma {expected})"
  nan: "{count} de {size} valores son NaN o infinitos"
  no_function: "No está definida la función {names}"
  or: " ni "
  stopped_before: "; el código se detuvo con {type}: {message}{where} antes de definirla"
  count: " ({count} de {total} muestras)"
  structural: "{title}{count}: {message}"
  not_symmetric: "{title} en {count} de {total} muestras (máx. |M − Mᵀ| = {error}). {advice}"
  fix_pieces: " Corrige primero las piezas: {found}."
  piece: "{part} tiene {code}"
  match: "{title}: tus valores coinciden con el modelo con {label} ({agree} de {total} muestras). {advice}"
  mismatch: "{title} en {count} de {total} muestras{where}. {advice}"
  nearest: " El error conocido más cercano es {label} ({codes}), pero no explica del todo los valores: quizá haya dos errores a la vez."
  entries: " (componentes que difieren: {names}{more})"
  more: " y {count} más"
  joint: "articulación {i}"

sandbox:
  no_answer: "sin respuesta en {seconds} s {what}: se detuvo el proceso"
  load_too_long: "el código de nivel superior no terminó dentro del tiempo límite{cell}: se detuvo el proceso"
  running_cell: " (estaba ejecutando {cell})"
  total_time: "se alcanzó el tiempo límite de toda la entrega {what}: se detuvo el proceso"
  out_of_memory: "el proceso se quedó sin memoria {what} ({how})"
  cpu_time: "el proceso agotó su tiempo de CPU {what} ({how})"
  ended: "el proceso terminó {what} ({how})"
  still_running: seguía en ejecución
  killed_by: "terminado por la señal {signal}"
  exited: "salió con el estado {status}"
  while_sending: al enviarle las entradas
  while_receiving: mientras recibía sus entradas
  while_loading: "mientras ejecutaba el código de nivel superior de la entrega"
  in_call: "en {function} (muestra {sample})"
  wrote_to_channel: "la entrega escribió en el canal del corrector"
  oversized: "mensaje demasiado grande en el canal del corrector"
  unreadable: "mensaje ilegible en el canal del corrector"
  unexpected: "mensaje inesperado del proceso de la entrega"
  malformed_frame: "el proceso de la entrega envió un mensaje '{kind}' mal formado (un campo de tipo incorrecto o fuera de rango)"
  out_of_order: "la entrega escribió en el canal del corrector (respuesta mal formada o fuera de orden)"
  inconsistent_shape: respuesta con una forma incoherente
  malformed_answer: "la entrega escribió en el canal del corrector (respuesta mal formada)"

student_robot:
  no_robot: no se indicó ningún robot
  no_file: "la entrega no trae {file} y no se indicó ningún robot"
  too_large: "mayor de {mb} MB"
  not_built: "no se puede leer ({error})"
  too_slow: "tardó más de {seconds} s en leerse (demasiado grande o anidado demasiado)"
  needs_memory: necesita demasiada memoria
  reader_status: "el lector terminó con el estado {status}"
  limits: "no se puede leer dentro de los límites del corrector ({how}: p. ej. alias de YAML que se expanden a un documento enorme)"
  expands: "su contenido se expande a más de {mb} MB (¿alias de YAML?)"
  not_utf8: no es texto UTF-8
  not_yaml: "no es YAML válido ({problem})"
  unreadable_yaml: "YAML ilegible ({error}: anidado demasiado o un número demasiado largo)"
  too_many_joints: "se pueden corregir como mucho {max_dof} articulaciones, hay {count}"
  out_of_range: "no se puede leer ({error}: un valor fuera de rango o anidado demasiado)"

submission:
  cannot_read: "{file}: no se puede leer ({error})"
  symlink: "{file}: es un enlace simbólico (las entregas deben ser ficheros o carpetas normales)"
  not_file: "{file}: no es un fichero ni una carpeta"
  not_source: "{file}: se esperaba un fichero .py o un cuaderno .ipynb, no '{entry}'"
  too_large: "{file}: mayor de {mb} MB"
  too_many_files: "{file}: más de {count} ficheros"
  too_large_total: "{file}: mayor de {mb} MB en total"
  no_source: "{file}: no hay ningún fichero .py ni cuaderno .ipynb en la carpeta"
  several: "{file}: varios ficheros candidatos ({names}); el campo 'entry' del enunciado debe indicar cuál se corrige"
  not_utf8: "{file}: no es texto UTF-8"
  nul_bytes: "{file}: contiene bytes NUL (no es un fichero fuente de Python)"
  not_notebook: "{file}: no es un cuaderno legible ({error})"

feedback:
  samples_within: "{passed} de {total} muestras dentro de la tolerancia: {score} / {weight} puntos."
  graded_function: " (función corregida: {function})"
  worst_sample: "Peor muestra (n.º {sample}): {inputs}"
  expected: "esperado: {value}"
  got: "obtenido: {value}"
  largest_difference: "mayor diferencia {error} en {at}"
  load_error: "Tu código lanzó {type}: {message}{where} al cargarse.{more}"
  next_cells_ran: " Las celdas siguientes se ejecutaron igualmente."
  notebook: "Cuaderno: {note}."
  no_isolation: "Nota: este corrector se ejecutó sin aislamiento del sistema operativo."
  default_title: Modelo dinámico
  overall: "{title}: {score} / {max_score} puntos (robot {robot}, corregido en {seconds} s)."
  printed: "Tu código imprimió (primera parte):"
  heading: "{title}: comentarios"
  score_line: "**Nota: {score} / {max_score}**. Robot `{robot}`, fichero {file}, corregido en {seconds} s."
  table_header: "| Parte | Nota | Muestras | Diagnóstico |"
  correct: correcto
  course_step: " (paso del curso {step})"
  worst_heading: "Peor muestra:"
  sample: "muestra n.º {sample}"
  while_running: Al ejecutar tu código
  printed_heading: Lo que imprimió tu código (primera parte)
  term_title: "{title}: {file} con {robot}"
  term_part: parte
  term_score: nota
  term_samples: muestras
  term_diagnosis: diagnóstico
  term_total: "total {score} / {max_score}   ({seconds} s, aislamiento: {level})"
  batch_done: "{graded} corregidas, {skipped} ya corregidas antes, {failed} fallidas; libro de notas: {gradebook} (tiempo {wall} s, CPU {cpu} s)"
  wrote: "escritos {results} y {feedback}"
  grader_failed: "El corrector no ha podido corregir esta entrega ({error}). No es un error de tu código: se ha avisado a tu profesor."

summary:
  title: "{title}: resumen de la clase"
  overview: "{count} entregas, robot {robot}. Nota media {mean} / {max_score}, mediana {median}; {full} con la nota máxima."
  parts_heading: Notas por parte
  part_table_header: "| Parte | Media | Mediana | Nota máxima | Cero |"
  codes_heading: Qué ha fallado en la clase
  codes_intro: "Cuántas entregas recibieron cada diagnóstico (una entrega cuenta una vez por código)."
  code_table_header: "| Diagnóstico | Paso del curso | Entregas | Partes | Qué significa |"
  no_codes: Todas las partes corregidas de todas las entregas son correctas.
  failed_heading: Entregas que no llegaron a ejecutarse bien
  failed_intro: "Su código lanzó un error, tardó demasiado, se quedó sin memoria, terminó, no devolvió números o no se pudo leer:"
  failed_table_header: "| Entrega | Nota | Diagnósticos | Primer mensaje |"
  no_failed: Todas las entregas se ejecutaron.
  grader_errors: "El propio corrector falló en {count} entrega(s) (ver la columna status del libro de notas)."
  plot_scores: Distribución de notas por parte
  plot_codes: Diagnósticos en la clase
  axis_points: puntos
  axis_submissions: entregas

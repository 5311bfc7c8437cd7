# The live dashboard: a Shiny app over the memory, for operators watching long campaigns.
# It reads (dashboard-data.R) and never writes; the memory is polled with a cheap
# fingerprint and re-read only when something changed.

#' A live dashboard of the memory
#'
#' A Shiny app that reads the memory as runs write to it: the runs (status, strategy,
#' reference, progress, pending ask/tell point, best and final score), one run's
#' evaluations by phase with its best-so-far line, a task's reduced bounds (the paper's
#' Fig. 4), the objects and their nearest neighbours by stored shape embedding, and, given
#' an experiment, its comparison (the paper's Table II and paired plots), updated as its
#' runs finish.
#'
#' The dashboard only reads. Given a URL, it opens the memory read-only (a SQLite file
#' with SQLite's read-only flag; a PostgreSQL session in read-only mode), and reads outside
#' any transaction, so it never holds a write lock and never delays a run. Every `refresh`
#' seconds one query checks for changes; after one (a live run changes the memory at each
#' evaluation) the dashboard reads every run's row and best score again: on a SQLite memory
#' on a 2-core machine, 0.3 s at 2,000 runs (60,000 evaluations) and 1.4 s at 20,000 runs
#' (600,000), so give a memory that large a `refresh` of several seconds.
#'
#' The app has no login: whoever reaches its port sees every task, run, score, object,
#' host name and process id of the memory. It listens on this machine only (`host =
#' "127.0.0.1"`) by default. To watch it from another one, keep that and forward the port
#' (`ssh -L 8080:127.0.0.1:8080 robot-host`), or serve it behind a proxy that
#' authenticates; `host = "0.0.0.0"` shows it to the whole network.
#'
#' @param memory A memory URL (opened read-only), `NULL` for the default memory (see
#'   [dcf_memory()]), or an open [dcf_memory()] (read through as it is).
#' @param experiment Optionally a [dcf_experiment()] result, or the RDS file it was saved
#'   to, to compare. Its runs' status and final scores are read from the memory as they
#'   finish, for the runs the memory holds: the experiment must have been run on this
#'   memory (when it recorded which), and a run must have the unit's task, id and seed
#'   (run ids alone repeat from one memory to another). Other runs keep the experiment's
#'   stored results; a note in the tab says which were shown.
#' @param port,host Where to serve the app (`host`: the address it listens on; see above
#'   before you give another than the loopback).
#' @param refresh Seconds between checks of the memory for changes.
#' @param launch.browser Open a browser on the app.
#' @returns `dcf_dashboard()` runs the app until it is stopped. `dcf_dashboard_app()`
#'   returns the app object (for [shiny::runApp()] or [shiny::testServer()]).
#' @family memory
#' @export
#' @examplesIf interactive() && requireNamespace("shiny", quietly = TRUE)
#' dcf_dashboard()
dcf_dashboard <- function(memory = NULL, experiment = NULL, port = NULL, host = "127.0.0.1",
                          refresh = 2, launch.browser = interactive()) {
  if (!is.null(port)) check_count(port, min = 1, max = 65535)
  check_string(host)
  check_flag(launch.browser)
  app <- dcf_dashboard_app(memory, experiment = experiment, refresh = refresh)
  if (!is.null(port)) check_port_free(host, port)
  shiny::runApp(app, port = port, host = host, launch.browser = launch.browser)
}

# A port another server holds is said before shiny says "Listening on" it and then fails
# with httpuv's "Failed to create server" (a plain error).
check_port_free <- function(host, port, call = rlang::caller_env()) {
  server <- tryCatch(httpuv::startServer(host, port, list()), error = identity)
  if (inherits(server, "error")) {
    dcf_abort(c("Can't serve the dashboard on {.val {host}} port {port}: {conditionMessage(server)}.",
                i = "Another server may hold the port: choose another {.arg port}."),
              class = "dashboard", call = call)
  }
  httpuv::stopServer(server)
  invisible(port)
}

#' @rdname dcf_dashboard
#' @export
dcf_dashboard_app <- function(memory = NULL, experiment = NULL, refresh = 2) {
  if (!requireNamespace("shiny", quietly = TRUE)) {
    dcf_abort(c("The dashboard needs the package {.pkg shiny}.",
                i = "On Debian: {.code apt-get install r-cran-shiny}."),
              class = "dashboard")
  }
  check_number(refresh, min = 0.1)
  experiment <- dashboard_read_experiment(experiment)
  owned <- !is_memory(memory)
  if (owned) memory <- memory_open_read_only(memory %||% memory_default_url(), arg = "memory")
  check_memory(memory)
  shiny::shinyApp(
    ui = dashboard_ui(has_experiment = !is.null(experiment)),
    server = dashboard_server(memory, experiment, refresh),
    onStart = function() {
      if (owned) shiny::onStop(function() dcf_memory_close(memory))
    }
  )
}

dashboard_ui <- function(has_experiment) {
  tabs <- list(
    shiny::tabPanel(
      "Runs",
      shiny::h3("Runs"),
      shiny::tableOutput("runs"),
      shiny::uiOutput("runs_note"),
      shiny::selectInput("run", "Run", choices = character()),
      shiny::plotOutput("run_plot", height = "360px"),
      shiny::tableOutput("evaluations")
    ),
    shiny::tabPanel(
      "Bounds",
      shiny::selectInput("task", "Task", choices = character()),
      shiny::textOutput("bounds_note"),
      shiny::plotOutput("bounds_plot", height = "420px"),
      shiny::tableOutput("bounds_table")
    ),
    shiny::tabPanel(
      "Objects",
      shiny::tableOutput("objects"),
      shiny::selectInput("object", "Object", choices = character()),
      shiny::h4("Nearest neighbours by shape"),
      shiny::tableOutput("neighbours")
    )
  )
  if (has_experiment) {
    tabs <- c(tabs, list(shiny::tabPanel(
      "Experiment",
      shiny::h3("Final performance per object and condition (Table II)"),
      shiny::textOutput("experiment_note"),
      shiny::tableOutput("comparison"),
      shiny::tableOutput("tests"),
      shiny::plotOutput("paired_tl", height = "360px"),
      shiny::plotOutput("paired_ml", height = "360px")
    )))
  }
  shiny::fluidPage(
    title = "dcf dashboard",
    shiny::titlePanel("dcf: the long-term memory, live"),
    shiny::textOutput("memory"),
    do.call(shiny::tabsetPanel, c(list(id = "tab"), tabs))
  )
}

dashboard_server <- function(memory, experiment, refresh) {
  force(memory)
  force(experiment)
  function(input, output, session) {
    # Re-read only when the memory's fingerprint changes.
    changed <- shiny::reactivePoll(refresh * 1000, session,
                                   checkFunc = function() dashboard_signature(memory),
                                   valueFunc = function() dashboard_signature(memory))
    output$memory <- shiny::renderText(format(memory))
    runs <- dashboard_serve_runs(input, output, session, memory, changed)
    dashboard_serve_run(input, output, memory, changed, runs)
    dashboard_serve_bounds(input, output, session, memory, changed, runs)
    dashboard_serve_objects(input, output, session, memory, changed)
    comparison <- if (!is.null(experiment)) {
      dashboard_serve_experiment(output, memory, experiment, changed)
    }
  }
}

# The columns that hold scores, shown as text on their own scale (dashboard_show_scores()).
dashboard_score_columns <- c("best", "final", "score", "raw", "mean", "sd", "median", "worst",
                             "regret", "mean_a", "mean_b")

# Select input `id` offered `choices`, keeping the user's choice while it is one of them,
# else the last choice (the newest run) or the first.
dashboard_keep_choice <- function(input, session, id, choices, last = TRUE) {
  current <- shiny::isolate(input[[id]])
  selected <- if (!is.null(current) && current %in% choices) current
              else if (length(choices)) choices[[if (last) length(choices) else 1L]]
  shiny::updateSelectInput(session, id, choices = choices, selected = selected)
}

# The runs tab; returns the runs table, which the other tabs choose from.
dashboard_serve_runs <- function(input, output, session, memory, changed) {
  read <- shiny::reactive({
    changed()
    dcf_runs(memory)
  })
  runs <- shiny::reactive(dashboard_runs(memory, read()))
  output$runs_note <- shiny::renderUI(lapply(dashboard_owner_notes(read()), shiny::p))
  shown <- shiny::reactive(dashboard_show_scores(runs(), c("best", "final"), runs()$task))
  output$runs <- shiny::renderTable(
    shown(), na = "", digits = 2,
    align = function() dashboard_align(shown(), dashboard_score_columns)
  )
  shiny::observe(dashboard_keep_choice(input, session, "run", as.character(runs()$run)))
  runs
}

# The tab of one run: its evaluations, plotted and listed.
dashboard_serve_run <- function(input, output, memory, changed, runs) {
  run_id <- shiny::reactive({
    shiny::req(input$run)
    as.integer(input$run)
  })
  output$run_plot <- shiny::renderPlot({
    changed()
    shiny::req(run_id() %in% runs()$run)
    dashboard_run_plot(memory, run_id())
  })
  evaluations <- shiny::reactive({
    changed()
    shiny::req(run_id() %in% runs()$run)
    dashboard_show_scores(dashboard_evaluations(memory, run_id()), c("score", "raw"))
  })
  output$evaluations <- shiny::renderTable(
    evaluations(), na = "", digits = 3,
    align = function() dashboard_align(evaluations(), dashboard_score_columns)
  )
}

# The tab of a task's reduced bounds.
dashboard_serve_bounds <- function(input, output, session, memory, changed, runs) {
  shiny::observe(dashboard_keep_choice(input, session, "task", unique(runs()$task),
                                       last = FALSE))
  bounds <- shiny::reactive({
    changed()
    shiny::req(input$task)
    memory_bounds_load(memory, input$task)
  })
  output$bounds_note <- shiny::renderText({
    if (is.null(bounds())) {
      paste0("No reduced bounds are stored for \"", input$task, "\" (see dcf_reduce_bounds()).")
    } else {
      paste0("Reduced bounds of \"", input$task, "\" (the paper's Algorithm 1 and Fig. 4).")
    }
  })
  output$bounds_plot <- shiny::renderPlot({
    shiny::req(bounds())
    plot(bounds())
  })
  output$bounds_table <- shiny::renderTable({
    shiny::req(bounds())
    as.data.frame(bounds())
  }, na = "", digits = 3)
}

# The tab of the semantic memory: objects, and the nearest ones to a chosen shape.
dashboard_serve_objects <- function(input, output, session, memory, changed) {
  objects <- shiny::reactive({
    changed()
    dashboard_objects(memory)
  })
  output$objects <- shiny::renderTable(objects(), na = "")
  shiny::observe(dashboard_keep_choice(input, session, "object",
                                       objects()$object[objects()$embedded], last = FALSE))
  output$neighbours <- shiny::renderTable({
    changed()
    shiny::req(input$object)
    dashboard_neighbours(memory, input$object)
  }, na = "", digits = 3)
}

# The tab of an experiment: its comparison as its runs finish, which it returns.
dashboard_serve_experiment <- function(output, memory, experiment, changed) {
  current <- shiny::reactive({
    changed()
    dashboard_experiment(experiment, memory)
  })
  comparison <- shiny::reactive(dcf_compare(current()$experiment))
  shown <- shiny::reactive(dashboard_show_comparison(comparison()))
  output$experiment_note <- shiny::renderText(current()$note)
  output$comparison <- shiny::renderTable(
    shown()$table, na = "",
    align = function() dashboard_align(shown()$table, dashboard_score_columns)
  )
  output$tests <- shiny::renderTable(
    shown()$tests, na = "",
    align = function() dashboard_align(shown()$tests, c(dashboard_score_columns, "p_value"))
  )
  output$paired_tl <- shiny::renderPlot(plot(comparison(), type = "paired_tl"))
  output$paired_ml <- shiny::renderPlot(plot(comparison(), type = "paired_ml"))
  comparison
}

#include "study/slurm.hpp"

#include <sys/wait.h>

#include <cstdio>
#include <sstream>

#include "core/error.hpp"

namespace caldera::slurm {

std::string shell_quote(const std::string& text) {
  std::string q = "'";
  for (const char c : text) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

int shell(const std::string& command, std::string& output) {
  output.clear();
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return -1;
  char buf[4096];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, pipe)) > 0) output.append(buf, n);
  const int status = pclose(pipe);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string batch_script(const ArrayJob& job) {
  std::ostringstream s;
  s << "#!/bin/bash\n";
  s << "#SBATCH --job-name=" << job.name << "\n";
  s << "#SBATCH --array=0-" << (job.tasks == 0 ? 0 : job.tasks - 1) << "\n";
  s << "#SBATCH --time=" << job.time << "\n";
  s << "#SBATCH --cpus-per-task=" << job.cpus << "\n";
  if (!job.memory.empty()) s << "#SBATCH --mem=" << job.memory << "\n";
  s << "#SBATCH --signal=B:TERM@" << job.signal_lead << "\n";
  s << "#SBATCH --requeue\n";
  s << "#SBATCH --open-mode=append\n";
  s << "#SBATCH --chdir=" << job.workdir << "\n";
  s << "#SBATCH --output=" << job.log_dir << "/%A_%a.out\n";
  for (const std::string& o : job.options) s << "#SBATCH " << o << "\n";
  s << R"(# Written by `caldera submit`. Each array task runs the runs on its line of the manifest with
# `caldera task`, which records each run in its own directory (state.json); `caldera sync`
# takes what finished into the catalogue.
set -u
export OMP_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}
task=${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}
)";
  for (const std::string& line : job.prologue) s << line << "\n";
  s << R"(dirs=$(sed -n "$((SLURM_ARRAY_TASK_ID + 1))p" )" << shell_quote(job.manifest) << R"()
echo "caldera task $task (restart ${SLURM_RESTART_COUNT:-0}) on $(hostname) at $(date -u +%FT%TZ): $dirs"
)" << R"(# SIGTERM (from --signal before the time limit, from `scancel --batch --signal=TERM`, from
# scancel, or from Slurm at the limit) goes on to caldera, which checkpoints its run and exits
# with 143.
pid=
trap '[[ -n $pid ]] && kill -TERM $pid 2>/dev/null' TERM INT
)" << shell_quote(job.caldera) << R"( task $dirs &
pid=$!
wait $pid
rc=$?
# A trapped signal ends `wait` early: wait on while caldera runs, then once more for its own
# exit status (bash keeps the status of a child it has reaped, so this also holds when caldera
# ended between the signal and the check).
while kill -0 $pid 2>/dev/null; do
  wait $pid
  rc=$?
done
wait $pid
again=$?
((again != 127)) && rc=$again
if ((rc == 143 || rc == 130)); then
  # Stopped after a checkpoint. While the job still runs (the time limit is near, or it was
  # sent `scancel --batch --signal=TERM`), put it back in the queue to resume; a cancelled job,
  # or one at its time limit, is completing and stays so: its run is interrupted, for the next
  # `caldera submit`.
  state=$(squeue -h -j "$task" -o %T 2>/dev/null)
  if [[ $state == RUNNING ]]; then
    scontrol requeue "$task" && echo "caldera task $task: requeued to resume from its checkpoint"
  fi
fi
exit $rc
)";
  return s.str();
}

std::string submit(const std::string& script_path, std::string* notice) {
  std::string out;
  const int rc = shell("sbatch --parsable " + shell_quote(script_path), out);
  while (!out.empty() && (out.back() == '\n' || out.back() == ' ')) out.pop_back();
  // --parsable prints "jobid" or "jobid;cluster" on a line of its own; the output also holds
  // what sbatch wrote to stderr (warnings), on other lines.
  std::string job;
  std::istringstream lines(out);
  for (std::string line; std::getline(lines, line);) {
    const std::string id = line.substr(0, line.find(';'));
    if (!id.empty() && id.find_first_not_of("0123456789") == std::string::npos) {
      job = id;
      break;
    }
  }
  const std::string said = out.empty() ? "(no message)" : out;
  // A job id is given once Slurm has taken the job, whatever else sbatch says or how it ends.
  if (!job.empty()) {
    if (notice != nullptr && (rc != 0 || out != job)) *notice = "sbatch " + script_path + ": " + said;
    return job;
  }
  // Only an sbatch that exited with an error and named no job has surely taken none.
  if (rc > 0) throw SbatchRefused("sbatch refused " + script_path + ": " + said);
  throw RunError("sbatch " + script_path + (rc < 0 ? " ended without an exit status" : " exited 0") +
                 " but named no job id: " + said + "; the job may be queued: see squeue");
}

namespace {

/// The value of `key=` in one line of `scontrol show job -o`.
std::string field(const std::string& line, const std::string& key) {
  const std::string k = " " + key + "=";
  std::size_t at = line.find(k);
  if (at == std::string::npos && line.rfind(key + "=", 0) == 0) at = 0;
  else if (at == std::string::npos) return "";
  else ++at;
  at += key.size() + 1;
  const std::size_t end = line.find(' ', at);
  return line.substr(at, end == std::string::npos ? std::string::npos : end - at);
}

}  // namespace

std::map<std::string, TaskState> task_states(const std::vector<std::string>& jobs, std::string* error) {
  std::map<std::string, TaskState> states;
  for (const std::string& job : jobs) {
    if (job.empty() || job.find_first_not_of("0123456789") != std::string::npos) continue;
    std::string out;
    if (shell("scontrol show job -o " + job, out) != 0) {
      // A job the controller has forgotten is simply gone; anything else means Slurm did not say.
      if (out.find("Invalid job id") == std::string::npos && error != nullptr && error->empty()) {
        while (!out.empty() && out.back() == '\n') out.pop_back();
        *error = "scontrol show job " + job + ": " + (out.empty() ? "failed" : out);
      }
      continue;
    }
    std::istringstream lines(out);
    std::string line;
    while (std::getline(lines, line)) {
      const std::string array = field(line, "ArrayJobId"), task = field(line, "ArrayTaskId");
      if (array != job || task.empty()) continue;
      TaskState t{field(line, "JobState"), std::atoll(field(line, "Restarts").c_str())};
      // A pending remainder of an array shows as one line with a range ("3-5" or "3,5,7").
      std::istringstream parts(task);
      std::string part;
      while (std::getline(parts, part, ',')) {
        const std::size_t pct = part.find('%');
        if (pct != std::string::npos) part = part.substr(0, pct);
        const std::size_t dash = part.find('-');
        const long lo = std::atol(part.c_str()), hi = dash == std::string::npos ? lo : std::atol(part.c_str() + dash + 1);
        for (long k = lo; k <= hi; ++k) states[job + "_" + std::to_string(k)] = t;
      }
    }
  }
  return states;
}

long time_limit_seconds(const std::string& text) {
  // Split "days-rest" and the colon fields of rest; every field a non-negative integer.
  long days = 0;
  std::string rest = text;
  const std::size_t dash = text.find('-');
  const auto number = [](const std::string& s, long& v) {
    if (s.empty() || s.find_first_not_of("0123456789") != std::string::npos || s.size() > 9) return false;
    v = std::stol(s);
    return true;
  };
  if (dash != std::string::npos) {
    if (!number(text.substr(0, dash), days)) return -1;
    rest = text.substr(dash + 1);
  }
  std::vector<long> f;
  std::istringstream parts(rest);
  std::string part;
  while (std::getline(parts, part, ':')) {
    long v = 0;
    if (!number(part, v)) return -1;
    f.push_back(v);
  }
  if (rest.empty() || rest.back() == ':' || f.empty() || f.size() > 3) return -1;
  if (dash != std::string::npos) {  // days-hours[:minutes[:seconds]]
    const long h = f[0], m = f.size() > 1 ? f[1] : 0, s = f.size() > 2 ? f[2] : 0;
    return ((days * 24 + h) * 60 + m) * 60 + s;
  }
  if (f.size() == 1) return f[0] * 60;              // minutes
  if (f.size() == 2) return f[0] * 60 + f[1];       // minutes:seconds
  return (f[0] * 60 + f[1]) * 60 + f[2];            // hours:minutes:seconds
}

bool active(const std::string& state) {
  for (const char* s : {"PENDING", "RUNNING", "REQUEUED", "REQUEUE_HOLD", "REQUEUE_FED", "CONFIGURING", "COMPLETING",
                        "SUSPENDED", "RESIZING", "RESV_DEL_HOLD", "SIGNALING", "STAGE_OUT", "STOPPED"}) {
    if (state == s) return true;
  }
  return false;
}

}  // namespace caldera::slurm

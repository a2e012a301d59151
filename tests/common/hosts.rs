//! Test "machines": network namespaces joined by veth links to a bridge in a switch
//! namespace, so processes on different hosts share no loopback and talk over a real (if
//! virtual) Ethernet with multicast, as lab machines on one subnet do. Everything is torn
//! down on drop, processes included. Needs root (the CI runs the tests as root, inside a
//! private network namespace of its own, so nothing here touches the machine's network).

use std::process::{Child, Command, Stdio};

pub struct Hosts {
    prefix: String,
    names: Vec<String>,
}

fn ip(args: &[&str]) {
    let out = Command::new("ip").args(args).output().expect("ip (iproute2) runs");
    assert!(out.status.success(), "ip {}: {}", args.join(" "), String::from_utf8_lossy(&out.stderr));
}

impl Hosts {
    /// Hosts `names` on 10.77.0.0/24 (the k-th is 10.77.0.k+1), joined by a bridge without
    /// multicast snooping (no IGMP querier here; every host hears every multicast).
    pub fn new(names: &[&str]) -> Hosts {
        // Unique per set too, so two tests of one binary (threads of one process) can each make hosts.
        static SETS: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
        let set = SETS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let prefix = format!("vt{}x{set}", std::process::id() % 100_000);
        let hosts = Hosts { prefix: prefix.clone(), names: names.iter().map(|n| n.to_string()).collect() };
        let switch = hosts.ns("sw");
        ip(&["netns", "add", &switch]);
        ip(&["-n", &switch, "link", "set", "lo", "up"]);
        ip(&["-n", &switch, "link", "add", "br0", "type", "bridge", "mcast_snooping", "0"]);
        ip(&["-n", &switch, "link", "set", "br0", "up"]);
        for (k, name) in names.iter().enumerate() {
            let ns = hosts.ns(name);
            let (inner, outer) = (format!("{prefix}h{k}"), format!("{prefix}p{k}"));
            ip(&["netns", "add", &ns]);
            ip(&["link", "add", &inner, "type", "veth", "peer", "name", &outer]);
            ip(&["link", "set", &inner, "netns", &ns]);
            ip(&["link", "set", &outer, "netns", &switch]);
            ip(&["-n", &switch, "link", "set", &outer, "master", "br0", "up"]);
            ip(&["-n", &ns, "link", "set", "lo", "up"]);
            ip(&["-n", &ns, "addr", "add", &format!("10.77.0.{}/24", k + 1), "dev", &inner]);
            ip(&["-n", &ns, "link", "set", &inner, "up", "multicast", "on"]);
            ip(&["-n", &ns, "route", "add", "224.0.0.0/4", "dev", &inner]);
        }
        hosts
    }

    fn ns(&self, name: &str) -> String {
        format!("{}-{name}", self.prefix)
    }

    /// The switch end of host `name`'s link.
    fn port(&self, name: &str) -> String {
        let k = self.names.iter().position(|n| n == name).expect("a host of this set");
        format!("{}p{k}", self.prefix)
    }

    /// Cuts host `name` off the network (its cable pulled at the switch): the host keeps its
    /// address and its own processes keep talking among themselves.
    #[allow(dead_code)]
    pub fn cut(&self, name: &str) {
        ip(&["-n", &self.ns("sw"), "link", "set", &self.port(name), "down"]);
    }

    /// Plugs host `name` back in.
    #[allow(dead_code)]
    pub fn restore(&self, name: &str) {
        ip(&["-n", &self.ns("sw"), "link", "set", &self.port(name), "up"]);
    }

    /// A command that runs on host `name`.
    pub fn command(&self, name: &str, program: &str) -> Command {
        let mut cmd = Command::new("ip");
        cmd.args(["netns", "exec", &self.ns(name), program]);
        cmd.stdin(Stdio::null());
        cmd
    }

    /// Starts `cmd` (from [`Hosts::command`]).
    pub fn spawn(cmd: &mut Command) -> Child {
        cmd.spawn().expect("the command starts")
    }

    /// Kills every process on host `name` with SIGKILL (the machine "loses power").
    pub fn kill_all(&self, name: &str) {
        for pid in self.pids(name) {
            let _ = Command::new("kill").args(["-9", &pid.to_string()]).status();
        }
    }

    pub fn pids(&self, name: &str) -> Vec<u32> {
        let out = Command::new("ip").args(["netns", "pids", &self.ns(name)]).output().expect("ip runs");
        String::from_utf8_lossy(&out.stdout).split_whitespace().filter_map(|p| p.parse().ok()).collect()
    }
}

impl Drop for Hosts {
    fn drop(&mut self) {
        for name in self.names.clone() {
            self.kill_all(&name);
        }
        for name in self.names.iter().map(String::as_str).chain(["sw"]) {
            let _ = Command::new("ip").args(["netns", "del", &self.ns(name)]).status();
        }
    }
}

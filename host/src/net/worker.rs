//! Handshake work off the real-time path. Every Diffie-Hellman operation
//! of the link (answering a `Hello`, making one, taking its answer) is a
//! [`Job`] for a [`Handshaker`]: inline, where a caller wants the answer at
//! once (the simulated network, the benches), or on a worker thread at
//! normal scheduling priority, fed through a bounded queue (a full queue
//! drops the job, and the caller counts it), whose results the 1 kHz tick
//! collects without waiting.

use super::handshake::{Answer, Initiator, Refusal, Responder};
use super::key::SiteKeys;
use super::noise::Split;
use protocol::datagram::{self, MAX_DATAGRAM};
use std::collections::VecDeque;
use std::net::{SocketAddr, UdpSocket};
use std::sync::mpsc::{self, Receiver, SyncSender, TrySendError};

/// Jobs waiting for the worker at most: the handshake budget is a few a
/// second, so more would only hold a flood's jobs.
pub const QUEUE: usize = 4;

/// A datagram's bytes, by value (no allocation on the tick).
#[derive(Clone, Copy)]
pub struct Datagram {
    bytes: [u8; MAX_DATAGRAM],
    len: usize,
}

impl Datagram {
    /// A copy of `b`, or `None` if longer than any datagram.
    pub fn of(b: &[u8]) -> Option<Self> {
        let mut bytes = [0u8; MAX_DATAGRAM];
        bytes.get_mut(..b.len())?.copy_from_slice(b);
        Some(Datagram {
            bytes,
            len: b.len(),
        })
    }

    pub fn as_bytes(&self) -> &[u8] {
        &self.bytes[..self.len]
    }
}

/// Handshake work to do.
pub enum Job {
    /// Slave site: answer this `Hello` from `from`, received at `now_us`.
    Answer {
        now_us: u64,
        hello: Datagram,
        from: Option<SocketAddr>,
    },
    /// Master site: a new attempt at `now_us`, its `Hello` stamped
    /// `wall_us`.
    Start { now_us: u64, wall_us: u64 },
    /// Master site: take this `HelloReply`.
    Take { reply: Datagram },
    /// Master site: take this `Cookie`, received at `now_us`.
    Cookie { now_us: u64, cookie: Datagram },
}

/// What came of a [`Job`].
pub enum Done {
    /// A `Hello` answered: the unconfirmed session and its `HelloReply`.
    Answered {
        split: Split,
        reply: Datagram,
        from: Option<SocketAddr>,
    },
    /// Over budget: the `Cookie` answering a `Hello` from `from`.
    Cookie {
        reply: Datagram,
        from: Option<SocketAddr>,
    },
    /// A new attempt's `Hello`, for the peer.
    Hello(Datagram),
    /// A `Cookie` taken: the next attempt can be made at once.
    CookieTaken,
    /// A `HelloReply` taken: the new session.
    Established(Split),
    /// Refused, to be counted by its cause.
    Refused(Refusal),
}

/// The handshake state of one site and its keys: does the jobs.
struct Core {
    keys: SiteKeys,
    responder: Responder,
    initiator: Initiator,
}

impl Core {
    fn run(&mut self, job: Job) -> Done {
        let mut out = [0u8; MAX_DATAGRAM];
        match job {
            Job::Answer {
                now_us,
                hello,
                from,
            } => {
                let Ok(parts) = datagram::parse(hello.as_bytes()) else {
                    return Done::Refused(Refusal::WrongKey);
                };
                let answer = self
                    .responder
                    .answer(&self.keys, now_us, &parts, from, &mut out);
                let reply = |n: usize| Datagram::of(&out[..n]).expect("an answer fits a datagram");
                match answer {
                    Ok(Answer::Session(split, n)) => Done::Answered {
                        split,
                        reply: reply(n),
                        from,
                    },
                    Ok(Answer::Cookie(n)) => Done::Cookie {
                        reply: reply(n),
                        from,
                    },
                    Err(why) => Done::Refused(why),
                }
            }
            Job::Start { now_us, wall_us } => {
                match self.initiator.start(&self.keys, now_us, wall_us, &mut out) {
                    Ok(n) => Done::Hello(Datagram::of(&out[..n]).expect("a hello fits")),
                    Err(why) => Done::Refused(why),
                }
            }
            Job::Cookie { now_us, cookie } => {
                let Ok(parts) = datagram::parse(cookie.as_bytes()) else {
                    return Done::Refused(Refusal::Stale);
                };
                match self.initiator.take_cookie(&self.keys, now_us, &parts) {
                    Ok(()) => Done::CookieTaken,
                    Err(why) => Done::Refused(why),
                }
            }
            Job::Take { reply } => {
                let Ok(parts) = datagram::parse(reply.as_bytes()) else {
                    return Done::Refused(Refusal::WrongKey);
                };
                match self.initiator.take_reply(&self.keys, &parts) {
                    Ok(split) => Done::Established(split),
                    Err(why) => Done::Refused(why),
                }
            }
        }
    }
}

enum Mode {
    Inline(Box<Core>),
    Worker {
        jobs: SyncSender<Job>,
        done: Receiver<Done>,
    },
}

/// Runs the handshake jobs of one endpoint, inline or on its own thread.
pub struct Handshaker {
    mode: Mode,
    ready: VecDeque<Done>,
}

impl Handshaker {
    /// Jobs done at once, on the caller's thread.
    pub fn inline(keys: SiteKeys, handshakes_per_s: u32) -> Self {
        Handshaker {
            mode: Mode::Inline(Box::new(Core {
                keys,
                responder: Responder::new(handshakes_per_s),
                initiator: Initiator::new(),
            })),
            ready: VecDeque::new(),
        }
    }

    /// Move the jobs to a worker thread at normal scheduling priority (a
    /// real-time policy the caller runs under is dropped there). The thread
    /// ends when the handshaker is dropped. With a socket, the thread sends
    /// each `Cookie` itself (counted as a refusal for the rate limit), so
    /// a flood of them costs the tick nothing. If the thread cannot be
    /// made, every later job is dropped and the error returned.
    pub fn start_worker(&mut self, socket: Option<UdpSocket>) -> std::io::Result<()> {
        if !self.is_inline() {
            return Ok(());
        }
        let (jobs, job_rx) = mpsc::sync_channel::<Job>(QUEUE);
        let (done_tx, done) = mpsc::channel::<Done>();
        let Mode::Inline(mut core) = std::mem::replace(&mut self.mode, Mode::Worker { jobs, done })
        else {
            return Ok(());
        };
        std::thread::Builder::new()
            .name("mmt-handshake".into())
            .spawn(move || {
                crate::pacing::clear_realtime_priority();
                for job in job_rx {
                    let done = match (core.run(job), &socket) {
                        (
                            Done::Cookie {
                                reply,
                                from: Some(to),
                            },
                            Some(sock),
                        ) => {
                            // Lost when the socket is full, like any datagram.
                            let _ = sock.send_to(reply.as_bytes(), to);
                            Done::Refused(Refusal::RateLimited)
                        }
                        (done, _) => done,
                    };
                    if done_tx.send(done).is_err() {
                        break;
                    }
                }
            })?;
        Ok(())
    }

    /// Are jobs done at once ([`Handshaker::inline`])?
    pub fn is_inline(&self) -> bool {
        matches!(self.mode, Mode::Inline(_))
    }

    /// Hand over `job`; false if the queue was full and it was dropped.
    pub fn submit(&mut self, job: Job) -> bool {
        match &mut self.mode {
            Mode::Inline(core) => {
                let done = core.run(job);
                self.ready.push_back(done);
                true
            }
            Mode::Worker { jobs, .. } => match jobs.try_send(job) {
                Ok(()) => true,
                Err(TrySendError::Full(_) | TrySendError::Disconnected(_)) => false,
            },
        }
    }

    /// The next result, without waiting.
    pub fn take(&mut self) -> Option<Done> {
        if let Some(d) = self.ready.pop_front() {
            return Some(d);
        }
        match &self.mode {
            Mode::Inline(_) => None,
            Mode::Worker { done, .. } => done.try_recv().ok(),
        }
    }
}

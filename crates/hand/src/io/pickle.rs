//! A Python pickle reader and writer for the subset that `torch.save` and plain data use
//! (protocols 2-5 opcodes for None, bools, ints, floats, strings, bytes, lists, tuples, dicts, globals,
//! REDUCE / NEWOBJ / BUILD, persistent ids, memo). Objects of unknown classes are kept symbolically.

use std::collections::HashMap;

/// A decoded pickle value.
#[derive(Debug, Clone, PartialEq)]
pub enum Pickle {
    None,
    Bool(bool),
    Int(i64),
    Float(f64),
    Str(String),
    Bytes(Vec<u8>),
    List(Vec<Pickle>),
    Tuple(Vec<Pickle>),
    /// Key-value pairs in insertion order.
    Dict(Vec<(Pickle, Pickle)>),
    /// A class or function reference `module.name`.
    Global {
        module: String,
        name: String,
    },
    /// `callable(*args)` that the reader does not evaluate (REDUCE, NEWOBJ).
    Call {
        callable: Box<Pickle>,
        args: Box<Pickle>,
    },
    /// `object.__setstate__(state)` (BUILD) on an unevaluated object.
    Build {
        object: Box<Pickle>,
        state: Box<Pickle>,
    },
    /// A persistent id (torch: storage references).
    PersistentId(Box<Pickle>),
}

impl Pickle {
    /// The string, if this is one.
    pub fn as_str(&self) -> Option<&str> {
        match self {
            Pickle::Str(s) => Some(s),
            _ => None,
        }
    }

    /// The integer, if this is one.
    pub fn as_int(&self) -> Option<i64> {
        match self {
            Pickle::Int(i) => Some(*i),
            Pickle::Bool(b) => Some(*b as i64),
            _ => None,
        }
    }

    /// Items of a list or tuple.
    pub fn as_seq(&self) -> Option<&[Pickle]> {
        match self {
            Pickle::List(v) | Pickle::Tuple(v) => Some(v),
            _ => None,
        }
    }

    /// The value stored under a string key of a dict.
    pub fn get(&self, key: &str) -> Option<&Pickle> {
        match self {
            Pickle::Dict(items) => items
                .iter()
                .find(|(k, _)| k.as_str() == Some(key))
                .map(|(_, v)| v),
            _ => None,
        }
    }

    /// True for a reference to `module.name`.
    pub fn is_global(&self, module: &str, name: &str) -> bool {
        matches!(self, Pickle::Global { module: m, name: n } if m == module && n == name)
    }
}

/// Decodes a pickle byte stream; errors are messages with the byte offset.
pub fn read_pickle(bytes: &[u8]) -> Result<Pickle, String> {
    Reader { bytes, pos: 0 }.run()
}

struct Reader<'a> {
    bytes: &'a [u8],
    pos: usize,
}

enum Slot {
    Value(Pickle),
    Mark,
}

impl Reader<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8], String> {
        if self.pos + n > self.bytes.len() {
            return Err(format!(
                "truncated pickle: need {n} bytes at offset {}, have {}",
                self.pos,
                self.bytes.len() - self.pos
            ));
        }
        let s = &self.bytes[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    fn u8(&mut self) -> Result<u8, String> {
        Ok(self.take(1)?[0])
    }

    fn uint(&mut self, n: usize) -> Result<u64, String> {
        let b = self.take(n)?;
        Ok(b.iter().rev().fold(0u64, |acc, &x| (acc << 8) | x as u64))
    }

    fn line(&mut self) -> Result<String, String> {
        let start = self.pos;
        let end = self.bytes[start..]
            .iter()
            .position(|&b| b == b'\n')
            .ok_or_else(|| format!("truncated pickle: unterminated line at offset {start}"))?;
        self.pos = start + end + 1;
        String::from_utf8(self.bytes[start..start + end].to_vec())
            .map_err(|_| format!("non-UTF-8 name at offset {start}"))
    }

    fn string(&mut self, n: usize) -> Result<String, String> {
        let at = self.pos;
        String::from_utf8(self.take(n)?.to_vec())
            .map_err(|_| format!("invalid UTF-8 string at offset {at}"))
    }

    fn run(mut self) -> Result<Pickle, String> {
        let mut stack: Vec<Slot> = Vec::new();
        let mut memo: HashMap<u64, Pickle> = HashMap::new();
        fn pop(stack: &mut Vec<Slot>, at: usize) -> Result<Pickle, String> {
            match stack.pop() {
                Some(Slot::Value(v)) => Ok(v),
                _ => Err(format!("stack underflow at offset {at}")),
            }
        }
        fn pop_mark(stack: &mut Vec<Slot>, at: usize) -> Result<Vec<Pickle>, String> {
            let mut items = Vec::new();
            loop {
                match stack.pop() {
                    Some(Slot::Value(v)) => items.push(v),
                    Some(Slot::Mark) => break,
                    None => return Err(format!("no MARK on the stack at offset {at}")),
                }
            }
            items.reverse();
            Ok(items)
        }
        fn top(stack: &mut [Slot], at: usize) -> Result<&mut Pickle, String> {
            match stack.last_mut() {
                Some(Slot::Value(v)) => Ok(v),
                _ => Err(format!("stack underflow at offset {at}")),
            }
        }
        loop {
            let at = self.pos;
            let op = self.u8()?;
            let value = match op {
                0x80 => {
                    let proto = self.u8()?;
                    if proto > 5 {
                        return Err(format!("unsupported pickle protocol {proto}"));
                    }
                    continue;
                }
                0x95 => {
                    self.take(8)?;
                    continue;
                }
                b'.' => return pop(&mut stack, at),
                b'(' => {
                    stack.push(Slot::Mark);
                    continue;
                }
                b'}' => Pickle::Dict(Vec::new()),
                b']' => Pickle::List(Vec::new()),
                b')' => Pickle::Tuple(Vec::new()),
                0x8f => Pickle::List(Vec::new()),
                b't' => Pickle::Tuple(pop_mark(&mut stack, at)?),
                0x85..=0x87 => {
                    let n = (op - 0x84) as usize;
                    let mut items: Vec<Pickle> = (0..n)
                        .map(|_| pop(&mut stack, at))
                        .collect::<Result<_, _>>()?;
                    items.reverse();
                    Pickle::Tuple(items)
                }
                b'a' => {
                    let v = pop(&mut stack, at)?;
                    match top(&mut stack, at)? {
                        Pickle::List(l) => l.push(v),
                        _ => return Err(format!("APPEND to a non-list at offset {at}")),
                    }
                    continue;
                }
                b'e' | 0x90 => {
                    let items = pop_mark(&mut stack, at)?;
                    match top(&mut stack, at)? {
                        Pickle::List(l) => l.extend(items),
                        _ => return Err(format!("APPENDS to a non-list at offset {at}")),
                    }
                    continue;
                }
                b's' => {
                    let v = pop(&mut stack, at)?;
                    let k = pop(&mut stack, at)?;
                    match top(&mut stack, at)? {
                        Pickle::Dict(d) => d.push((k, v)),
                        _ => return Err(format!("SETITEM on a non-dict at offset {at}")),
                    }
                    continue;
                }
                b'u' => {
                    let items = pop_mark(&mut stack, at)?;
                    if items.len() % 2 != 0 {
                        return Err(format!("SETITEMS with an odd item count at offset {at}"));
                    }
                    match top(&mut stack, at)? {
                        Pickle::Dict(d) => {
                            let mut it = items.into_iter();
                            while let (Some(k), Some(v)) = (it.next(), it.next()) {
                                d.push((k, v));
                            }
                        }
                        _ => return Err(format!("SETITEMS on a non-dict at offset {at}")),
                    }
                    continue;
                }
                b'q' | b'r' | 0x94 => {
                    let key = match op {
                        b'q' => self.uint(1)?,
                        b'r' => self.uint(4)?,
                        _ => memo.len() as u64,
                    };
                    let v = top(&mut stack, at)?.clone();
                    memo.insert(key, v);
                    continue;
                }
                b'h' | b'j' => {
                    let key = self.uint(if op == b'h' { 1 } else { 4 })?;
                    memo.get(&key)
                        .cloned()
                        .ok_or_else(|| format!("memo key {key} unset at offset {at}"))?
                }
                b'c' => {
                    let module = self.line()?;
                    let name = self.line()?;
                    Pickle::Global { module, name }
                }
                0x93 => {
                    let name = pop(&mut stack, at)?;
                    let module = pop(&mut stack, at)?;
                    match (module, name) {
                        (Pickle::Str(module), Pickle::Str(name)) => Pickle::Global { module, name },
                        _ => return Err(format!("STACK_GLOBAL without strings at offset {at}")),
                    }
                }
                b'R' | 0x81 => {
                    let args = pop(&mut stack, at)?;
                    let callable = pop(&mut stack, at)?;
                    reduce(callable, args)
                }
                b'b' => {
                    let state = pop(&mut stack, at)?;
                    let object = pop(&mut stack, at)?;
                    Pickle::Build {
                        object: Box::new(object),
                        state: Box::new(state),
                    }
                }
                b'Q' => Pickle::PersistentId(Box::new(pop(&mut stack, at)?)),
                b'N' => Pickle::None,
                0x88 => Pickle::Bool(true),
                0x89 => Pickle::Bool(false),
                b'J' => Pickle::Int(self.uint(4)? as u32 as i32 as i64),
                b'K' => Pickle::Int(self.uint(1)? as i64),
                b'M' => Pickle::Int(self.uint(2)? as i64),
                0x8a => {
                    let n = self.u8()? as usize;
                    if n > 8 {
                        return Err(format!(
                            "LONG1 of {n} bytes does not fit i64 at offset {at}"
                        ));
                    }
                    let b = self.take(n)?;
                    let mut v: i64 = 0;
                    for (i, &x) in b.iter().enumerate() {
                        v |= (x as i64) << (8 * i);
                    }
                    if n > 0 && n < 8 && b[n - 1] & 0x80 != 0 {
                        v -= 1i64 << (8 * n);
                    }
                    Pickle::Int(v)
                }
                b'G' => Pickle::Float(f64::from_bits(u64::from_be_bytes(
                    self.take(8)?.try_into().unwrap_or([0; 8]),
                ))),
                b'X' => {
                    let n = self.uint(4)? as usize;
                    Pickle::Str(self.string(n)?)
                }
                0x8c => {
                    let n = self.uint(1)? as usize;
                    Pickle::Str(self.string(n)?)
                }
                0x8d => {
                    let n = self.uint(8)? as usize;
                    Pickle::Str(self.string(n)?)
                }
                b'B' | b'C' | 0x8e => {
                    let n = self.uint(match op {
                        b'B' => 4,
                        b'C' => 1,
                        _ => 8,
                    })? as usize;
                    Pickle::Bytes(self.take(n)?.to_vec())
                }
                b'0' => {
                    stack.pop();
                    continue;
                }
                b'1' => {
                    pop_mark(&mut stack, at)?;
                    continue;
                }
                b'2' => top(&mut stack, at)?.clone(),
                other => {
                    return Err(format!(
                        "unsupported pickle opcode 0x{other:02x} at offset {at}"
                    ))
                }
            };
            stack.push(Slot::Value(value));
        }
    }
}

/// Evaluates the few callables whose meaning is plain data; keeps the rest symbolic.
fn reduce(callable: Pickle, args: Pickle) -> Pickle {
    if callable.is_global("collections", "OrderedDict")
        && args.as_seq().is_some_and(|a| a.is_empty())
    {
        return Pickle::Dict(Vec::new());
    }
    Pickle::Call {
        callable: Box::new(callable),
        args: Box::new(args),
    }
}

/// Encodes a value as a protocol-2 pickle (what `torch.save` writes).
pub fn write_pickle(value: &Pickle) -> Vec<u8> {
    let mut out = vec![0x80, 2];
    emit(value, &mut out);
    out.push(b'.');
    out
}

fn emit(v: &Pickle, out: &mut Vec<u8>) {
    match v {
        Pickle::None => out.push(b'N'),
        Pickle::Bool(b) => out.push(if *b { 0x88 } else { 0x89 }),
        Pickle::Int(i) => {
            if (0..256).contains(i) {
                out.extend([b'K', *i as u8]);
            } else if (0..65536).contains(i) {
                out.push(b'M');
                out.extend_from_slice(&(*i as u16).to_le_bytes());
            } else if (i32::MIN as i64..=i32::MAX as i64).contains(i) {
                out.push(b'J');
                out.extend_from_slice(&(*i as i32).to_le_bytes());
            } else {
                out.extend([0x8a, 8]);
                out.extend_from_slice(&i.to_le_bytes());
            }
        }
        Pickle::Float(f) => {
            out.push(b'G');
            out.extend_from_slice(&f.to_bits().to_be_bytes());
        }
        Pickle::Str(s) => {
            out.push(b'X');
            out.extend_from_slice(&(s.len() as u32).to_le_bytes());
            out.extend_from_slice(s.as_bytes());
        }
        Pickle::Bytes(b) => {
            out.push(b'B');
            out.extend_from_slice(&(b.len() as u32).to_le_bytes());
            out.extend_from_slice(b);
        }
        Pickle::List(items) => {
            out.push(b']');
            if !items.is_empty() {
                out.push(b'(');
                items.iter().for_each(|x| emit(x, out));
                out.push(b'e');
            }
        }
        Pickle::Tuple(items) => match items.len() {
            0 => out.push(b')'),
            1..=3 => {
                items.iter().for_each(|x| emit(x, out));
                out.push(0x84 + items.len() as u8);
            }
            _ => {
                out.push(b'(');
                items.iter().for_each(|x| emit(x, out));
                out.push(b't');
            }
        },
        Pickle::Dict(items) => {
            out.push(b'}');
            if !items.is_empty() {
                out.push(b'(');
                for (k, x) in items {
                    emit(k, out);
                    emit(x, out);
                }
                out.push(b'u');
            }
        }
        Pickle::Global { module, name } => {
            out.push(b'c');
            out.extend_from_slice(module.as_bytes());
            out.push(b'\n');
            out.extend_from_slice(name.as_bytes());
            out.push(b'\n');
        }
        Pickle::Call { callable, args } => {
            emit(callable, out);
            emit(args, out);
            out.push(b'R');
        }
        Pickle::Build { object, state } => {
            emit(object, out);
            emit(state, out);
            out.push(b'b');
        }
        Pickle::PersistentId(id) => {
            emit(id, out);
            out.push(b'Q');
        }
    }
}

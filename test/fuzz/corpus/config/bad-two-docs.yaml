organization: a
---
organization: b

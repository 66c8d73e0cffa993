from smi_console.cli import main

raise SystemExit(main())
